//! Tests of the registry: names, rules, symbols, key orders, linspace.

use super::*;

/// Values that break each rule: one of them is outside every rule of the registry.
const PROBES: [f64; 8] = [f64::NAN, f64::INFINITY, -2.0, -1.0, -0.5, 0.0, 1.0, 1.5];

#[test]
fn ids_index_their_entries() {
    for (i, p) in ModelParam::ALL.into_iter().enumerate() {
        assert_eq!(MODEL[i].id, ParamId::Model(p));
    }
    for (i, p) in RunParam::ALL.into_iter().enumerate() {
        assert_eq!(RUN[i].id, ParamId::Run(p));
    }
    for (i, p) in ControlParam::ALL.into_iter().enumerate() {
        let e = &CONTROL[i];
        assert_eq!(e.id, ParamId::Control(p));
        assert_eq!(ControlParam::parse(e.name), Some(p));
        for a in e.aliases {
            assert_eq!(ControlParam::parse(a), Some(p), "alias {a}");
        }
    }
}

#[test]
fn names_are_unique_within_a_group_and_parse_back() {
    for group in [&MODEL[..], &RUN[..], &CONTROL[..]] {
        for (i, e) in group.iter().enumerate() {
            for f in &group[i + 1..] {
                assert!(!f.is_named(e.name), "{} twice", e.name);
            }
            assert_eq!(ParamId::parse(&e.field()), Some(e.id), "{}", e.name);
        }
    }
    // model and run names share the `--set` namespace
    for e in &MODEL {
        assert!(RunParam::parse(e.name).is_none(), "{}", e.name);
    }
    assert_eq!(
        ParamId::parse("control.k"),
        Some(ParamId::Control(ControlParam::K))
    );
    assert_eq!(ParamId::parse("gama"), None);
    assert_eq!(ParamId::parse("control.gamma"), None);
}

#[test]
fn every_entry_has_a_symbol_a_meaning_and_a_step_on_the_ladder() {
    for e in entries() {
        assert!(!e.symbol.is_empty(), "{}", e.name);
        assert!(!e.meaning.is_empty(), "{}", e.name);
        assert_eq!(STEP_LADDER[e.default_rung()], e.step, "{}", e.name);
    }
    assert_eq!(paper_symbol("eta_s"), "η_s");
    assert_eq!(ModelParam::EtaS.entry().compact_symbol(), "ηs");
    assert_eq!(paper_symbol("gamma"), "γ");
    assert_eq!(paper_symbol("K"), "K", "control keys come back unchanged");
}

#[test]
fn every_rule_rejects_a_value_outside_it_naming_the_field() {
    for e in entries() {
        let Some(rule) = e.rule else {
            assert!(
                !e.kind.is_numeric() || e.kind == Kind::Count,
                "{} has no rule",
                e.name
            );
            continue;
        };
        let bad = PROBES
            .into_iter()
            .find(|x| !rule.holds(*x))
            .unwrap_or_else(|| panic!("no probe breaks the rule of {}", e.name));
        let msg = e.check(bad).unwrap_err().to_string();
        let expect_rule = if bad.is_finite() || matches!(rule, Rule::AboveFinite(_)) {
            rule.text()
        } else {
            Rule::Finite.text()
        };
        assert_eq!(
            msg,
            format!("{} must be {expect_rule}, got {bad}", e.field()),
            "{}",
            e.name
        );
        if let Some(good) = PROBES.into_iter().find(|x| x.is_finite() && rule.holds(*x)) {
            assert_eq!(e.check(good).unwrap(), good, "{}", e.name);
        }
    }
}

#[test]
fn rule_texts_are_the_messages_of_the_checks() {
    let text = |p: ModelParam| p.entry().rule.map(|r| r.text());
    assert_eq!(text(ModelParam::J11).as_deref(), Some("> 0"));
    assert_eq!(text(ModelParam::C).as_deref(), Some(">= 0"));
    assert_eq!(text(ModelParam::D).as_deref(), Some("in [0, 1)"));
    let control = |p: ControlParam| p.entry().rule.map(|r| r.text());
    assert_eq!(
        control(ControlParam::Phi).as_deref(),
        Some(">= 0 (0 = pure sgn)")
    );
    assert_eq!(
        control(ControlParam::TauD).as_deref(),
        Some("> 0 and finite")
    );
    assert_eq!(control(ControlParam::ModelError).as_deref(), Some("> -1"));
    assert_eq!(control(ControlParam::Zeta).as_deref(), Some("non-zero"));
    let e = RunParam::StepsPerPeriod.entry().check(3.0).unwrap_err();
    assert_eq!(
        e.to_string(),
        "steps_per_period must be in [4, 1e6] (finer steps: --integrator dopri), got 3"
    );
    let entry = RunParam::StepsPerPeriod.entry();
    assert!(entry.check(4.0).is_ok() && entry.check(1e6).is_ok());
    assert!(entry.check(1e6 + 1.0).is_err());
}

#[test]
fn scheme_keys_in_the_order_each_scheme_lists_them() {
    assert!(SchemeKind::None.keys().is_empty());
    assert_eq!(SchemeKind::Torque.keys(), ["T0"]);
    assert_eq!(SchemeKind::Periodic.keys(), ["gamma2", "Omega"]);
    assert_eq!(SchemeKind::Delayed.keys(), ["K", "tau_d", "difference"]);
    assert_eq!(
        SchemeKind::Adaptive.keys(),
        [
            "parameter",
            "zeta",
            "mu_min",
            "mu_max",
            "target",
            "beta_s",
            "orbit_set",
            "orbit_transient",
            "difference"
        ]
    );
    assert_eq!(
        SchemeKind::Sliding.keys(),
        [
            "lambda",
            "eta",
            "F",
            "phi",
            "model_error",
            "target",
            "amplitude",
            "target_omega",
            "phase",
            "offset",
            "orbit_set",
            "orbit_transient",
            "difference"
        ]
    );
    // every control key but `scheme` and `start` belongs to some scheme
    for e in &CONTROL {
        let always = matches!(e.uses, Uses::Always);
        let named = SchemeKind::ALL.iter().any(|s| s.keys().contains(&e.name));
        assert!(always != named, "{}", e.name);
    }
}

#[test]
fn panel_lists_every_model_parameter_once() {
    let mut names = model_names(PANEL_ORDER);
    names.sort_unstable();
    let mut all = model_names(ModelParam::ALL);
    all.sort_unstable();
    assert_eq!(names, all);
}

#[test]
fn linspace_roundings() {
    // numpy: 0.0 + 3·(3/120) is 0.07500000000000001
    let numpy = linspace(0.0, 3.0, 121, Spacing::Numpy);
    let fraction = linspace(0.0, 3.0, 121, Spacing::Fraction);
    assert_eq!(numpy[3], 0.07500000000000001);
    assert_eq!(fraction[3], 0.075);
    for v in [&numpy, &fraction] {
        assert_eq!((v.len(), v[0], v[120]), (121, 0.0, 3.0));
    }
    assert_eq!(linspace(2.0, 5.0, 1, Spacing::Numpy), [2.0]);
    assert_eq!(linspace(2.0, 5.0, 1, Spacing::Fraction), [2.0]);
    assert!(linspace(2.0, 5.0, 0, Spacing::Numpy).is_empty());
    assert!(linspace(2.0, 5.0, 0, Spacing::Fraction).is_empty());
}
