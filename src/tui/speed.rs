//! How fast the dashboard's integrator runs: a number of section periods per second of wall-clock
//! time, or as fast as the machine allows; `+` and `-` step through [`SPEED_LEVELS`].

/// How fast the worker integrates.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Speed {
    /// At most this many section periods per second of wall-clock time.
    PeriodsPerSecond(u32),
    /// As fast as the machine allows.
    Unlimited,
}

/// The speeds `+` and `-` step through, slowest first.
pub const SPEED_LEVELS: [Speed; 13] = [
    Speed::PeriodsPerSecond(1),
    Speed::PeriodsPerSecond(2),
    Speed::PeriodsPerSecond(5),
    Speed::PeriodsPerSecond(10),
    Speed::PeriodsPerSecond(20),
    Speed::PeriodsPerSecond(50),
    Speed::PeriodsPerSecond(100),
    Speed::PeriodsPerSecond(200),
    Speed::PeriodsPerSecond(500),
    Speed::PeriodsPerSecond(1000),
    Speed::PeriodsPerSecond(2000),
    Speed::PeriodsPerSecond(5000),
    Speed::Unlimited,
];

/// The speed the dashboard starts at.
pub const DEFAULT_SPEED: Speed = Speed::PeriodsPerSecond(500);

impl Speed {
    fn level(self) -> usize {
        SPEED_LEVELS
            .iter()
            .position(|s| *s == self)
            .unwrap_or_else(|| match self {
                Speed::Unlimited => SPEED_LEVELS.len() - 1,
                Speed::PeriodsPerSecond(p) => SPEED_LEVELS
                    .iter()
                    .rposition(|s| matches!(s, Speed::PeriodsPerSecond(q) if *q <= p))
                    .unwrap_or(0),
            })
    }

    /// The next faster level (Unlimited stays).
    pub fn faster(self) -> Speed {
        SPEED_LEVELS[(self.level() + 1).min(SPEED_LEVELS.len() - 1)]
    }

    /// The next slower level (1 period/s stays).
    pub fn slower(self) -> Speed {
        SPEED_LEVELS[self.level().saturating_sub(1)]
    }

    /// `500/s` or `max`.
    pub fn label(self) -> String {
        match self {
            Speed::PeriodsPerSecond(p) => format!("{p}/s"),
            Speed::Unlimited => "max".into(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn speed_levels_step_and_saturate() {
        assert_eq!(DEFAULT_SPEED.faster(), Speed::PeriodsPerSecond(1000));
        assert_eq!(Speed::Unlimited.faster(), Speed::Unlimited);
        assert_eq!(
            Speed::PeriodsPerSecond(1).slower(),
            Speed::PeriodsPerSecond(1)
        );
        assert_eq!(Speed::Unlimited.slower(), Speed::PeriodsPerSecond(5000));
        assert_eq!(
            Speed::PeriodsPerSecond(300).faster(),
            Speed::PeriodsPerSecond(500)
        );
    }
}
