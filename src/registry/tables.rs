//! The registry's tables: one [`Entry`] per model parameter, run setting and control key.

use super::*;

const fn model(
    id: ModelParam,
    name: &'static str,
    symbol: &'static str,
    meaning: &'static str,
    rule: Rule,
) -> Entry {
    Entry {
        id: ParamId::Model(id),
        name,
        aliases: &[],
        symbol,
        meaning,
        kind: Kind::Number,
        rule: Some(rule),
        step: DEFAULT_STEP,
        // η_s defaults to η (equation (2.7))
        required: !matches!(id, ModelParam::EtaS),
        uses: Uses::Always,
        target: None,
    }
}

/// The model parameters, in the order of [`ModelParam`] (docs/model.md §1). The rule of the
/// inertia products is the positive definiteness of the tensor, checked by
/// `Params::validate` (model) after the first six entries.
pub static MODEL: [Entry; 12] = {
    use ModelParam::*;
    use Rule::*;
    [
        model(
            J11,
            "j11",
            "J11",
            "moment of inertia about the pendulum axis",
            Above(0.0),
        ),
        model(
            J22,
            "j22",
            "J22",
            "moment of inertia about the second body axis",
            Finite,
        ),
        model(
            J33,
            "j33",
            "J33",
            "moment of inertia about the third body axis",
            Finite,
        ),
        model(J12, "j12", "J12", "product of inertia J12", Finite),
        model(J13, "j13", "J13", "product of inertia J13", Finite),
        model(J23, "j23", "J23", "product of inertia J23", Finite),
        model(C, "c", "c", "damping C/(J11 ωn)", AtLeast(0.0)),
        model(Rho, "rho", "ρ", "spin rate ω0/ωn", Finite),
        model(
            D,
            "d",
            "d",
            "relative modulation of the spin rate",
            Fraction,
        ),
        model(Eta, "eta", "η", "vibration frequency ω/ωn", Above(0.0)),
        model(
            EtaS,
            "eta_s",
            "η_s",
            "spin-modulation frequency ωs/ωn (defaults to η)",
            Above(0.0),
        ),
        model(
            Gamma,
            "gamma",
            "γ",
            "vibration amplitude: support acceleration over g0",
            AtLeast(0.0),
        ),
    ]
};

const fn run(
    id: RunParam,
    name: &'static str,
    symbol: &'static str,
    meaning: &'static str,
    kind: Kind,
    rule: Option<Rule>,
) -> Entry {
    Entry {
        id: ParamId::Run(id),
        name,
        aliases: &[],
        symbol,
        meaning,
        kind,
        rule,
        step: match kind {
            Kind::Count => 1.0,
            _ => DEFAULT_STEP,
        },
        required: matches!(id, RunParam::Beta0 | RunParam::V0),
        uses: Uses::Always,
        target: None,
    }
}

/// The run settings, in the order of [`RunParam`] (docs/model.md §3).
pub static RUN: [Entry; 7] = {
    use Kind::*;
    use RunParam::*;
    [
        run(
            Beta0,
            "beta0",
            "β0",
            "initial angle β(τ0)",
            Number,
            Some(Rule::Noted(
                &Rule::Between(-BETA_LIMIT, BETA_LIMIT),
                "the range where RK4 keeps its accuracy",
            )),
        ),
        run(
            V0,
            "v0",
            "v0",
            "initial angular velocity β'(τ0)",
            Number,
            Some(Rule::Noted(
                &Rule::Between(-V_LIMIT, V_LIMIT),
                "the range where RK4 keeps its accuracy",
            )),
        ),
        run(
            StepsPerPeriod,
            "steps_per_period",
            "steps_per_period",
            "RK4 steps per section period",
            Count,
            Some(Rule::Noted(
                &Rule::Between(4.0, 1e6),
                "finer steps: --integrator dopri",
            )),
        ),
        run(
            Transient,
            "transient",
            "transient",
            "section periods discarded first",
            Count,
            None,
        ),
        run(
            Periods,
            "periods",
            "periods",
            "section periods recorded or averaged",
            Count,
            None,
        ),
        run(
            Section,
            "section",
            "Ts",
            "section period 2π/η (eta) or 2π/η_s (eta_s)",
            Word,
            None,
        ),
        run(
            Tau0,
            "tau0",
            "τ0",
            "time of the first step (phase of the section)",
            Number,
            Some(Rule::Finite),
        ),
    ]
};

/// A control key read by every scheme, a finite number (the entries below say what differs).
const fn control(
    id: ControlParam,
    name: &'static str,
    symbol: &'static str,
    meaning: &'static str,
) -> Entry {
    Entry {
        id: ParamId::Control(id),
        name,
        aliases: &[],
        symbol,
        meaning,
        kind: Kind::Number,
        rule: Some(Rule::Finite),
        step: DEFAULT_STEP,
        required: false,
        uses: Uses::Always,
        target: None,
    }
}

/// The keys of the `[control]` table, in the order of [`ControlParam`]: `scheme` and `start`,
/// then the keys of each scheme in the order the scheme lists them ([`SchemeKind::keys`]).
pub static CONTROL: [Entry; 25] = {
    use ControlParam::*;
    use SchemeKind::{Adaptive, Delayed, Periodic, Sliding, Torque};
    const ADAPTIVE: Uses = Uses::Schemes(&[Adaptive]);
    const SLIDING: Uses = Uses::Schemes(&[Sliding]);
    const TARGETED: Uses = Uses::Schemes(&[Adaptive, Sliding]);
    const WORD: Kind = Kind::Word;
    const POSITIVE: Option<Rule> = Some(Rule::Above(0.0));
    const SINUSOID: Option<TargetKind> = Some(TargetKind::Sinusoid);
    const ORBIT: Option<TargetKind> = Some(TargetKind::Orbit);
    [
        Entry {
            kind: WORD,
            rule: None,
            ..control(Scheme, "scheme", "scheme", "the control law that is on")
        },
        control(
            Start,
            "start",
            "start",
            "time τ at which the control switches on",
        ),
        Entry {
            aliases: &["t0"],
            uses: Uses::Schemes(&[Torque]),
            ..control(T0, "T0", "T0", "constant torque")
        },
        Entry {
            uses: Uses::Schemes(&[Periodic]),
            ..control(Gamma2, "gamma2", "γ2", "amplitude of the periodic torque")
        },
        Entry {
            aliases: &["omega"],
            rule: POSITIVE,
            uses: Uses::Schemes(&[Periodic]),
            ..control(Omega, "Omega", "Ω", "frequency of the periodic torque")
        },
        Entry {
            aliases: &["k"],
            uses: Uses::Schemes(&[Delayed]),
            ..control(K, "K", "K", "delayed-feedback gain")
        },
        Entry {
            kind: Kind::Delay,
            rule: Some(Rule::AboveFinite(0.0)),
            uses: Uses::Schemes(&[Delayed]),
            ..control(
                TauD,
                "tau_d",
                "τd",
                "feedback delay: τ units, or periods as \"2T\"",
            )
        },
        Entry {
            kind: WORD,
            rule: None,
            uses: ADAPTIVE,
            ..control(
                Parameter,
                "parameter",
                "μ",
                "the adapted parameter, c or gamma",
            )
        },
        Entry {
            rule: Some(Rule::NonZero),
            uses: ADAPTIVE,
            ..control(Zeta, "zeta", "ζ", "adaptation stiffness")
        },
        Entry {
            kind: Kind::Optional,
            uses: ADAPTIVE,
            ..control(
                MuMin,
                "mu_min",
                "μmin",
                "lower bound of the adapted parameter",
            )
        },
        Entry {
            kind: Kind::Optional,
            uses: ADAPTIVE,
            ..control(
                MuMax,
                "mu_max",
                "μmax",
                "upper bound of the adapted parameter",
            )
        },
        Entry {
            rule: POSITIVE,
            uses: SLIDING,
            ..control(Lambda, "lambda", "λ", "slope of the sliding surface")
        },
        Entry {
            rule: POSITIVE,
            uses: SLIDING,
            ..control(Eta, "eta", "η", "reaching gain")
        },
        Entry {
            rule: Some(Rule::AtLeast(0.0)),
            uses: SLIDING,
            ..control(F, "F", "F", "bound on the model error |f − f̂|")
        },
        Entry {
            rule: Some(Rule::Noted(&Rule::AtLeast(0.0), "0 = pure sgn")),
            uses: SLIDING,
            ..control(Phi, "phi", "Φ", "boundary-layer width")
        },
        Entry {
            rule: Some(Rule::Above(-1.0)),
            uses: SLIDING,
            ..control(
                ModelError,
                "model_error",
                "model_error",
                "relative error of c, γ, ρ in the model f̂",
            )
        },
        Entry {
            kind: WORD,
            rule: None,
            uses: TARGETED,
            ..control(Target, "target", "target", "what the control steers to")
        },
        Entry {
            uses: ADAPTIVE,
            target: Some(TargetKind::Level),
            ..control(
                BetaS,
                "beta_s",
                "βs",
                "level the adaptive control steers β to",
            )
        },
        Entry {
            uses: SLIDING,
            target: SINUSOID,
            ..control(
                Amplitude,
                "amplitude",
                "A",
                "amplitude of the sinusoidal target",
            )
        },
        Entry {
            kind: Kind::Optional,
            rule: POSITIVE,
            uses: SLIDING,
            target: SINUSOID,
            ..control(
                TargetOmega,
                "target_omega",
                "ω",
                "target frequency (η when unset)",
            )
        },
        Entry {
            uses: SLIDING,
            target: SINUSOID,
            ..control(Phase, "phase", "φ", "phase of the sinusoidal target")
        },
        Entry {
            uses: SLIDING,
            target: SINUSOID,
            ..control(
                Offset,
                "offset",
                "offset",
                "offset of the sinusoidal target",
            )
        },
        Entry {
            kind: Kind::Pairs,
            rule: None,
            uses: TARGETED,
            target: ORBIT,
            ..control(
                OrbitSet,
                "orbit_set",
                "orbit_set",
                "where the target orbit is recorded",
            )
        },
        Entry {
            kind: Kind::Count,
            rule: None,
            uses: TARGETED,
            target: ORBIT,
            ..control(
                OrbitTransient,
                "orbit_transient",
                "orbit_transient",
                "section periods discarded before the target orbit is recorded",
            )
        },
        Entry {
            kind: WORD,
            rule: None,
            uses: Uses::Schemes(&[Delayed, Adaptive, Sliding]),
            ..control(
                Difference,
                "difference",
                "difference",
                "angle differences wrapped or raw",
            )
        },
    ]
};
