//! The example crate registers itself in an `sph-eos` registry, is built from a TOML table,
//! evaluated, and passes the same thermodynamic-consistency property test as the built-ins
//! (`sph_eos::consistency::check_state`, tolerance FD_TOL = 1e-6 of the pressure scale).

use eos_noble_abel::{NobleAbel, PACKING_LIMIT, register};
use proptest::prelude::*;
use sph_eos::consistency::{C2Rule, check_state};
use sph_eos::{EosError, EosRegistry, EosSpec, EquationOfState, GammaLawGas};

fn registry() -> EosRegistry {
    let mut reg = EosRegistry::with_builtins();
    register(&mut reg).unwrap();
    reg
}

#[test]
fn registers_next_to_the_builtins_and_builds_from_toml() {
    let reg = registry();
    assert!(reg.contains("noble-abel") && reg.contains("tillotson"));
    // A second registration under the same name is refused.
    let mut again = registry();
    assert_eq!(
        register(&mut again),
        Err(EosError::AlreadyRegistered("noble-abel".into()))
    );

    #[derive(serde::Deserialize)]
    struct Scene {
        gas: EosSpec,
    }
    let scene: Scene =
        toml::from_str("gas = { type = \"noble-abel\", gamma = 1.4, b = 1e-3, p_max = 1e12 }")
            .unwrap();
    let eos = reg.build_spec(&scene.gas).unwrap();
    assert_eq!(eos.name(), "noble-abel");

    // Evaluate against the closed forms: ρ = 200 kg/m³ fills 20 % covolume.
    let (rho, u) = (200.0, 3.0e5);
    let p = eos.pressure(rho, u);
    let p_exact = 0.4 * rho * u / 0.8;
    assert!((p - p_exact).abs() <= 1e-12 * p_exact);
    let c2_exact = 1.4 * p_exact / (rho * 0.8);
    assert!((eos.sound_speed_squared(rho, u) - c2_exact).abs() <= 1e-12 * c2_exact);
    let (mut pb, mut cb) = ([0.0; 1], [0.0; 1]);
    eos.evaluate(&[rho], &[u], &mut pb, &mut cb);
    assert!((pb[0] - p_exact).abs() <= 1e-12 * p_exact);
    assert!((cb[0] - c2_exact.sqrt()).abs() <= 1e-12 * c2_exact.sqrt());
    assert_eq!(eos.ideal_gamma(), None);
}

#[test]
fn bad_tables_give_clear_errors() {
    let reg = registry();
    let t: toml::Table =
        toml::from_str("type = \"noble-abel\"\ngamma = 1.4\ncovolume = 1e-3").unwrap();
    let msg = reg.build(&t).unwrap_err().to_string();
    assert!(
        msg.starts_with("noble-abel:") && msg.contains("covolume"),
        "{msg}"
    );
    let t: toml::Table = toml::from_str("type = \"noble-abel\"\ngamma = 1.4\nb = -1.0").unwrap();
    let msg = reg.build(&t).unwrap_err().to_string();
    assert!(msg.contains("`b`") && msg.contains("b >= 0"), "{msg}");
    // Without registration the type is unknown, and the error lists what is registered.
    let t: toml::Table = toml::from_str("type = \"noble-abel\"\ngamma = 1.4\nb = 0.0").unwrap();
    let msg = EosRegistry::with_builtins()
        .build(&t)
        .unwrap_err()
        .to_string();
    assert!(
        msg.contains("noble-abel") && msg.contains("gamma-law"),
        "{msg}"
    );
}

#[test]
fn zero_covolume_is_the_gamma_law_gas() {
    let na = NobleAbel::new(5.0 / 3.0, 0.0).unwrap();
    let ideal = GammaLawGas::new(5.0 / 3.0).unwrap();
    for (rho, u) in [(1e-3, 1.0), (1.0, 2.5), (1e3, 1e6)] {
        assert_eq!(na.pressure(rho, u), ideal.pressure(rho, u));
        let (a, b) = (na.sound_speed(rho, u), ideal.sound_speed(rho, u));
        assert!((a - b).abs() <= 1e-15 * b);
    }
}

#[test]
fn density_is_clamped_at_the_packing_limit() {
    let na = NobleAbel::new(1.4, 1e-3).unwrap();
    let rho_max = PACKING_LIMIT / 1e-3;
    let p = na.pressure(2.0 * rho_max, 1e5);
    assert!(p.is_finite() && p == na.pressure(rho_max, 1e5));
    assert_eq!(na.dp_drho(2.0 * rho_max, 1e5), 0.0);
    assert!(na.sound_speed(2.0 * rho_max, 1e5).is_finite());
    assert!(na.specific_energy(2.0 * rho_max, p).is_err());
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(1000))]

    /// Same thermodynamic-consistency property test as the built-in EOS, on a registry-built
    /// Noble–Abel gas, over its valid domain ρ < 0.99/b.
    #[test]
    fn noble_abel_is_thermodynamically_consistent(
        gamma in 1.05f64..2.0, b in 1e-4f64..1e-2, fill in 1e-4f64..0.98, u in 1e2f64..1e7,
    ) {
        let t: toml::Table = toml::from_str(&format!("type = \"noble-abel\"\ngamma = {gamma:e}\nb = {b:e}")).unwrap();
        let eos = registry().build(&t).unwrap();
        let rho = fill / b;
        check_state(eos.as_ref(), rho, u, 1.0, C2Rule::MaxZero, true).map_err(TestCaseError::fail)?;
        // The derived closed form c² = γP/(ρ(1 − bρ)).
        let want = gamma * eos.pressure(rho, u) / (rho * (1.0 - b * rho));
        prop_assert!((eos.sound_speed_squared(rho, u) - want).abs() <= 1e-12 * want);
    }
}
