use crate::KernelError;
use serde::{Deserialize, Serialize};
use std::fmt;
use std::str::FromStr;

/// The kernels a scene file can name. Serialised (serde, [`FromStr`], [`fmt::Display`]) in
/// kebab-case: `"wendland-c2"`, `"wendland-c4"`, `"wendland-c6"`, `"cubic-spline"`,
/// `"quintic-spline"`.
///
/// The default is [`KernelKind::WendlandC4`], the kernel of the paper (\[P\]: "For all
/// simulations, we use the fourth order Wendland kernel") and of spec §10's common
/// configuration.
///
/// A kind is itself a [`crate::Kernel`] (`Kernel<1>`, `<2>`, `<3>`) that dispatches to the
/// analytic kernel at run time; alternatively an application matches on the kind once and
/// calls a generic driver with the matching struct ([`crate::WendlandC4`], ...), which
/// monomorphises the driver per kernel.
///
/// ```
/// use sph_kernels::KernelKind;
/// let k: KernelKind = "cubic-spline".parse().unwrap();
/// assert_eq!(k, KernelKind::CubicSpline);
/// assert_eq!(k.to_string(), "cubic-spline");
/// assert_eq!(k.extent(), 2.0);
/// assert!("gaussian".parse::<KernelKind>().is_err());
/// ```
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum KernelKind {
    /// [`crate::WendlandC2`], extent 1.
    WendlandC2,
    /// [`crate::WendlandC4`], extent 1 (default).
    #[default]
    WendlandC4,
    /// [`crate::WendlandC6`], extent 1.
    WendlandC6,
    /// [`crate::CubicSpline`] (M4), extent 2.
    CubicSpline,
    /// [`crate::QuinticSpline`] (M6), extent 3.
    QuinticSpline,
}

const ALLOWED: &str = "wendland-c2, wendland-c4, wendland-c6, cubic-spline, quintic-spline";

impl KernelKind {
    /// Every kind, in declaration order.
    pub const ALL: [KernelKind; 5] = [
        KernelKind::WendlandC2,
        KernelKind::WendlandC4,
        KernelKind::WendlandC6,
        KernelKind::CubicSpline,
        KernelKind::QuinticSpline,
    ];

    /// The kebab-case name (the same as the kernel's [`crate::Kernel::name`]).
    pub fn name(self) -> &'static str {
        match self {
            KernelKind::WendlandC2 => "wendland-c2",
            KernelKind::WendlandC4 => "wendland-c4",
            KernelKind::WendlandC6 => "wendland-c6",
            KernelKind::CubicSpline => "cubic-spline",
            KernelKind::QuinticSpline => "quintic-spline",
        }
    }

    /// Support radius in units of h (the same in every dimension).
    pub fn extent(self) -> f64 {
        match self {
            KernelKind::WendlandC2 | KernelKind::WendlandC4 | KernelKind::WendlandC6 => 1.0,
            KernelKind::CubicSpline => 2.0,
            KernelKind::QuinticSpline => 3.0,
        }
    }
}

impl fmt::Display for KernelKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for KernelKind {
    type Err = KernelError;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        KernelKind::ALL
            .into_iter()
            .find(|k| k.name() == s)
            .ok_or_else(|| KernelError::UnknownKernel {
                name: s.to_owned(),
                allowed: ALLOWED,
            })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{CubicSpline, Kernel, QuinticSpline, WendlandC2, WendlandC4, WendlandC6};

    #[test]
    fn names_and_extents_match_the_kernels() {
        fn check<K: Kernel<2>>(kind: KernelKind, k: K) {
            assert_eq!(kind.name(), k.name());
            assert_eq!(kind.extent(), k.extent());
        }
        check(KernelKind::WendlandC2, WendlandC2);
        check(KernelKind::WendlandC4, WendlandC4);
        check(KernelKind::WendlandC6, WendlandC6);
        check(KernelKind::CubicSpline, CubicSpline);
        check(KernelKind::QuinticSpline, QuinticSpline);
    }

    #[test]
    fn string_round_trip_and_error() {
        for k in KernelKind::ALL {
            assert_eq!(k.to_string().parse::<KernelKind>().unwrap(), k);
        }
        let e = "WendlandC4".parse::<KernelKind>().unwrap_err();
        let msg = e.to_string();
        assert!(
            msg.contains("WendlandC4") && msg.contains("wendland-c4"),
            "{msg}"
        );
    }

    #[test]
    fn serde_round_trip_in_toml() {
        #[derive(Serialize, Deserialize, PartialEq, Debug)]
        struct Scene {
            kernel: KernelKind,
        }
        for k in KernelKind::ALL {
            let s = toml::to_string(&Scene { kernel: k }).unwrap();
            assert_eq!(s.trim(), format!("kernel = \"{k}\""));
            assert_eq!(toml::from_str::<Scene>(&s).unwrap(), Scene { kernel: k });
        }
        assert!(toml::from_str::<Scene>("kernel = \"gaussian\"").is_err());
    }
}
