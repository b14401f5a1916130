//! Strength-model contracts, parameter validation, the scene-file spec and the library.

use proptest::prelude::*;
use sph_strength::{
    ElasticPlastic, LIBRARY, NullStrength, StrengthError, StrengthInputs, StrengthModel,
    StrengthSpec, StrengthState, library,
};

fn state() -> impl Strategy<Value = StrengthState> {
    (
        1e-3f64..1e4,
        0.0f64..1e7,
        -1e9f64..1e10,
        0.0f64..2.0,
        -0.5f64..1.5,
    )
        .prop_map(|(rho, u, pressure, plastic_strain, damage)| StrengthState {
            rho,
            u,
            pressure,
            plastic_strain,
            damage,
        })
}

fn models() -> Vec<Box<dyn StrengthModel>> {
    vec![
        Box::new(NullStrength),
        Box::new(ElasticPlastic::new(25e9, 3.5e9).unwrap()),
        Box::new(
            ElasticPlastic::new(26.5e9, 1e9)
                .unwrap()
                .with_density_cutoff(2700.0, 0.8)
                .unwrap(),
        ),
        Box::new(ElasticPlastic::new(0.0, 0.0).unwrap()),
    ]
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    /// Trait contract: finite, non-negative μ and Y for every finite state.
    #[test]
    fn moduli_are_finite_and_non_negative(s in state()) {
        for m in models() {
            let (mu, y) = (m.shear_modulus(&s), m.yield_strength(&s));
            prop_assert!(mu.is_finite() && mu >= 0.0, "{}: mu = {mu}", m.name());
            prop_assert!(y.is_finite() && y >= 0.0, "{}: y = {y}", m.name());
            if !m.is_solid() {
                prop_assert_eq!((mu, y), (0.0, 0.0));
            }
        }
    }

    /// Trait contract: the batched form gives the same bits as the per-state calls.
    #[test]
    fn batched_evaluate_matches_per_state(states in prop::collection::vec(state(), 0..20)) {
        let rho: Vec<f64> = states.iter().map(|s| s.rho).collect();
        let u: Vec<f64> = states.iter().map(|s| s.u).collect();
        let p: Vec<f64> = states.iter().map(|s| s.pressure).collect();
        let e: Vec<f64> = states.iter().map(|s| s.plastic_strain).collect();
        let d: Vec<f64> = states.iter().map(|s| s.damage).collect();
        let inputs = StrengthInputs::new(&rho, &u, &p).with_plastic_strain(&e).with_damage(&d);
        for m in models() {
            let mut mu = vec![f64::NAN; states.len()];
            let mut y = vec![f64::NAN; states.len()];
            m.evaluate(&inputs, &mut mu, &mut y).unwrap();
            for (i, s) in states.iter().enumerate() {
                prop_assert_eq!(mu[i], m.shear_modulus(s));
                prop_assert_eq!(y[i], m.yield_strength(s));
            }
        }
    }

    /// Elastic–perfectly-plastic: constant μ0, Y0 for intact material above the cutoff,
    /// whatever ρ, u, P and ε_p are; (1 − D) scaling with damage; zero below the cutoff.
    #[test]
    fn elastic_plastic_is_constant_and_follows_damage_and_cutoff(s in state()) {
        let m = ElasticPlastic::new(22.7e9, 3.5e9).unwrap();
        let intact = StrengthState { damage: 0.0, ..s };
        prop_assert_eq!(m.shear_modulus(&intact), 22.7e9);
        prop_assert_eq!(m.yield_strength(&intact), 3.5e9);
        let dmg = s.damage.clamp(0.0, 1.0);
        prop_assert_eq!(m.shear_modulus(&s), (1.0 - dmg) * 22.7e9);
        prop_assert_eq!(m.yield_strength(&s), (1.0 - dmg) * 3.5e9);

        let c = m.with_density_cutoff(2900.0, 0.5).unwrap();
        let expanded = s.rho < 0.5 * 2900.0;
        prop_assert_eq!(c.shear_modulus(&intact) == 0.0, expanded);
        prop_assert_eq!(c.yield_strength(&intact) == 0.0, expanded);
    }
}

#[test]
fn nan_damage_is_read_as_intact_not_propagated() {
    let m = ElasticPlastic::new(25e9, 3.5e9).unwrap();
    let s = StrengthState {
        damage: f64::NAN,
        ..StrengthState::new(2680.0, 0.0, 0.0)
    };
    assert_eq!((m.shear_modulus(&s), m.yield_strength(&s)), (25e9, 3.5e9));
}

#[test]
fn evaluate_rejects_mismatched_slices() {
    let (rho, u, p) = ([1.0; 3], [0.0; 3], [0.0; 2]);
    let (mut mu, mut y) = ([0.0; 3], [0.0; 3]);
    for m in models() {
        let err = m
            .evaluate(&StrengthInputs::new(&rho, &u, &p), &mut mu, &mut y)
            .unwrap_err();
        assert_eq!(
            err,
            StrengthError::LengthMismatch {
                field: "pressure",
                expected: 3,
                found: 2
            }
        );
        let p3 = [0.0; 3];
        let err = m
            .evaluate(&StrengthInputs::new(&rho, &u, &p3), &mut mu[..1], &mut y)
            .unwrap_err();
        assert!(err.to_string().contains("`mu`"), "{err}");
        let e2 = [0.0; 2];
        let inputs = StrengthInputs::new(&rho, &u, &p3).with_plastic_strain(&e2);
        let err = m.evaluate(&inputs, &mut mu, &mut y).unwrap_err();
        assert!(err.to_string().contains("plastic_strain"), "{err}");
    }
}

#[test]
fn constructor_rejects_bad_parameters_naming_them() {
    for (mu, y, bad) in [
        (-1.0, 1.0, "shear_modulus"),
        (f64::NAN, 1.0, "shear_modulus"),
        (f64::INFINITY, 1.0, "shear_modulus"),
        (1.0, -1.0, "yield_strength"),
        (1.0, f64::NAN, "yield_strength"),
        (1.0, f64::INFINITY, "yield_strength"),
    ] {
        let err = ElasticPlastic::new(mu, y).unwrap_err();
        match &err {
            StrengthError::InvalidParameter { name, allowed, .. } => {
                assert_eq!(*name, bad);
                assert_eq!(*allowed, "[0, inf)");
            }
            other => panic!("unexpected error {other:?}"),
        }
        assert!(err.to_string().contains(bad) && err.to_string().contains("[0, inf)"));
    }
    let m = ElasticPlastic::new(1.0, 1.0).unwrap();
    for (rho0, eta, bad) in [
        (0.0, 0.5, "reference_density"),
        (-1.0, 0.5, "reference_density"),
        (f64::NAN, 0.5, "reference_density"),
        (1.0, -0.1, "eta_min"),
        (1.0, 1.5, "eta_min"),
        (1.0, f64::NAN, "eta_min"),
    ] {
        let err = m.with_density_cutoff(rho0, eta).unwrap_err();
        assert!(
            matches!(err, StrengthError::InvalidParameter { name, .. } if name == bad),
            "{err}"
        );
    }
}

#[test]
fn spec_parses_scene_file_forms() {
    let none: StrengthSpec = toml::from_str(r#"type = "none""#).unwrap();
    assert_eq!(none, StrengthSpec::None {});
    let m = none.build().unwrap();
    assert!(!m.is_solid());
    assert_eq!(m.name(), "none");

    let ep: StrengthSpec = toml::from_str(
        r#"
        type = "elastic-plastic"
        shear_modulus = 26.5e9
        yield_strength = 1.0e9
        "#,
    )
    .unwrap();
    let m = ep.build().unwrap();
    let s = StrengthState::new(2700.0, 0.0, 0.0);
    assert!(m.is_solid());
    assert_eq!(m.name(), "elastic-plastic");
    assert_eq!((m.shear_modulus(&s), m.yield_strength(&s)), (26.5e9, 1.0e9));

    let cut: StrengthSpec = toml::from_str(
        r#"
        type = "elastic-plastic"
        shear_modulus = 25e9
        yield_strength = 3.5e9
        density_cutoff = { reference_density = 2680.0, eta_min = 0.5 }
        "#,
    )
    .unwrap();
    let m = cut.build().unwrap();
    assert_eq!(m.shear_modulus(&StrengthState::new(1000.0, 0.0, 0.0)), 0.0);
    assert_eq!(m.shear_modulus(&StrengthState::new(2000.0, 0.0, 0.0)), 25e9);

    let lib: StrengthSpec = toml::from_str(
        r#"type = "library"
        material = "basalt""#,
    )
    .unwrap();
    let m = lib.build().unwrap();
    assert_eq!(m.shear_modulus(&s), 22.7e9);

    // Round trip through TOML.
    for spec in [none, ep, cut, lib] {
        let text = toml::to_string(&spec).unwrap();
        assert_eq!(
            toml::from_str::<StrengthSpec>(&text).unwrap(),
            spec,
            "{text}"
        );
    }
}

#[test]
fn spec_rejects_unknown_fields_types_and_bad_values() {
    let typo = toml::from_str::<StrengthSpec>(
        r#"
        type = "elastic-plastic"
        shear_modulus = 1e9
        yeild_strength = 1e9
        "#,
    );
    assert!(typo.is_err());
    let extra = toml::from_str::<StrengthSpec>(
        r#"type = "none"
        shear_modulus = 1e9"#,
    );
    assert!(extra.is_err(), "unknown field on `none` must be rejected");
    assert!(toml::from_str::<StrengthSpec>(r#"type = "johnson-cook""#).is_err());

    let neg: StrengthSpec = toml::from_str(
        r#"
        type = "elastic-plastic"
        shear_modulus = -1e9
        yield_strength = 1e9
        "#,
    )
    .unwrap();
    let err = neg.build().unwrap_err();
    assert!(err.to_string().contains("shear_modulus"), "{err}");

    let unknown = StrengthSpec::Library {
        material: "unobtainium".into(),
    };
    let err = unknown.build().unwrap_err();
    let msg = err.to_string();
    assert!(
        msg.contains("unobtainium") && msg.contains("granite"),
        "{msg}"
    );
}

#[test]
fn library_values_match_cited_source() {
    // validation.md §9.2 (Spheral MaterialPropertiesLib): values in Pa.
    let expected = [
        ("granite", 25e9, 3.5e9),
        ("basalt", 22.7e9, 3.5e9),
        ("aluminum", 26.5e9, 1.0e9),
    ];
    assert_eq!(LIBRARY.len(), expected.len());
    for (name, mu, y) in expected {
        let m = library(name).unwrap();
        assert_eq!((m.mu0(), m.y0()), (mu, y), "{name}");
        let entry = LIBRARY.iter().find(|e| e.name == name).unwrap();
        assert!(entry.citation.contains("Spheral"));
    }
}
