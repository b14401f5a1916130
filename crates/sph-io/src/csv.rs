//! CSV output with full round-trip precision, and the project's `final.csv` contract.

use crate::{IoError, atomic_write};
use sph_core::{Dim, Dimension, Vector};
use std::io::Write;
use std::path::Path;

/// One CSV column: a borrowed slice of floats or integers.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Column<'a> {
    /// Floating-point values, written so that parsing gives the same bits back.
    F64(&'a [f64]),
    /// Unsigned 64-bit integers (particle ids).
    U64(&'a [u64]),
    /// Signed 64-bit integers.
    I64(&'a [i64]),
    /// Unsigned 16-bit integers (material indices).
    U16(&'a [u16]),
}

impl Column<'_> {
    /// Number of rows.
    pub fn len(&self) -> usize {
        match self {
            Column::F64(v) => v.len(),
            Column::U64(v) => v.len(),
            Column::I64(v) => v.len(),
            Column::U16(v) => v.len(),
        }
    }

    /// True if the column has no rows.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    fn write_cell(&self, w: &mut impl Write, row: usize) -> std::io::Result<()> {
        match self {
            Column::F64(v) => write_f64(w, v[row]),
            Column::U64(v) => write!(w, "{}", v[row]),
            Column::I64(v) => write!(w, "{}", v[row]),
            Column::U16(v) => write!(w, "{}", v[row]),
        }
    }
}

/// Write `v` as the shortest decimal string that parses back to the same bits.
///
/// Rust's `{}` (Display) and `{:e}` (LowerExp) for `f64` both print the shortest
/// round-trip digits; `{}` never uses an exponent, so 1e-300 would take 300 characters.
/// We use `{}` for 1e-5 ≤ |v| < 1e16 (and 0) and `{:e}` outside, which numpy, pandas and
/// Rust's `parse` all read. Non-finite values are written as `NaN`, `inf`, `-inf`.
pub(crate) fn write_f64(w: &mut impl Write, v: f64) -> std::io::Result<()> {
    let a = v.abs();
    if a == 0.0 || !a.is_finite() || (1e-5..1e16).contains(&a) {
        write!(w, "{v}")
    } else {
        write!(w, "{v:e}")
    }
}

/// Write a CSV file (atomically): one header line, then one line per row.
///
/// `header` and `columns` must have the same length, every column the same number of rows,
/// and header names must be non-empty and free of commas, quotes and line breaks (so no
/// quoting is ever needed).
///
/// ```
/// use sph_io::{Column, write_csv};
/// let dir = std::env::temp_dir().join(format!("sph-io-doc-csv-{}", std::process::id()));
/// std::fs::create_dir_all(&dir).unwrap();
/// let p = dir.join("t.csv");
/// write_csv(&p, &["id", "x"], &[Column::U64(&[0, 1]), Column::F64(&[0.1, 1e-300])]).unwrap();
/// assert_eq!(std::fs::read_to_string(&p).unwrap(), "id,x\n0,0.1\n1,1e-300\n");
/// std::fs::remove_dir_all(&dir).unwrap();
/// ```
pub fn write_csv(
    path: impl AsRef<Path>,
    header: &[&str],
    columns: &[Column<'_>],
) -> Result<(), IoError> {
    if header.len() != columns.len() {
        return Err(IoError::invalid(
            "header",
            format!(
                "{} names for {} columns; must match",
                header.len(),
                columns.len()
            ),
        ));
    }
    for (k, h) in header.iter().enumerate() {
        if h.is_empty() || h.contains([',', '"', '\n', '\r']) {
            return Err(IoError::invalid(
                format!("header[{k}]"),
                format!("`{h}`; must be non-empty without commas, quotes or line breaks"),
            ));
        }
    }
    let rows = columns.first().map_or(0, Column::len);
    for (k, c) in columns.iter().enumerate() {
        if c.len() != rows {
            return Err(IoError::invalid(
                format!("columns[{k}] (`{}`)", header[k]),
                format!("{} rows, expected {rows} like the first column", c.len()),
            ));
        }
    }
    atomic_write(path, |w| {
        w.write_all(header.join(",").as_bytes())?;
        w.write_all(b"\n")?;
        for row in 0..rows {
            for (k, c) in columns.iter().enumerate() {
                if k > 0 {
                    w.write_all(b",")?;
                }
                c.write_cell(w, row)?;
            }
            w.write_all(b"\n")?;
        }
        Ok(())
    })
}

/// The end-of-run particle state the project's `final.csv` contract asks for: all slices
/// the same length, in SI units (or the scene's unit system).
#[derive(Debug, Clone, Copy)]
pub struct FinalState<'a, const D: usize> {
    /// Stable particle ids.
    pub id: &'a [u64],
    /// Material index (`MaterialId.0`).
    pub material: &'a [u16],
    /// Positions (m).
    pub pos: &'a [Vector<D>],
    /// Velocities (m/s).
    pub vel: &'a [Vector<D>],
    /// Masses (kg).
    pub mass: &'a [f64],
    /// Mass densities (kg/m^D).
    pub rho: &'a [f64],
    /// Specific internal energies (J/kg).
    pub u: &'a [f64],
    /// Pressures (Pa).
    pub pressure: &'a [f64],
    /// Sound speeds (m/s).
    pub sound_speed: &'a [f64],
    /// Smoothing lengths (m, project convention, see `sph-kernels`).
    pub h: &'a [f64],
}

/// The `final.csv` header for dimension `d` (1, 2 or 3):
/// `id,material,x[,y,z],vx[,vy,vz],mass,rho,u,P,cs,h`.
pub fn final_csv_header(d: usize) -> Vec<&'static str> {
    let mut h = vec!["id", "material"];
    h.extend_from_slice(&["x", "y", "z"][..d.min(3)]);
    h.extend_from_slice(&["vx", "vy", "vz"][..d.min(3)]);
    h.extend_from_slice(&["mass", "rho", "u", "P", "cs", "h"]);
    h
}

/// Write `final.csv` (or any path) in the project's output contract: header
/// [`final_csv_header`]`(D)`, one row per particle, full round-trip precision.
pub fn write_final_csv<const D: usize>(
    path: impl AsRef<Path>,
    s: &FinalState<'_, D>,
) -> Result<(), IoError>
where
    Dim<D>: Dimension<D>,
{
    let n = s.id.len();
    let lens = [
        ("material", s.material.len()),
        ("pos", s.pos.len()),
        ("vel", s.vel.len()),
        ("mass", s.mass.len()),
        ("rho", s.rho.len()),
        ("u", s.u.len()),
        ("pressure", s.pressure.len()),
        ("sound_speed", s.sound_speed.len()),
        ("h", s.h.len()),
    ];
    for (name, len) in lens {
        if len != n {
            return Err(IoError::invalid(
                format!("FinalState.{name}"),
                format!("length {len}, expected {n} (the length of `id`)"),
            ));
        }
    }
    let comp = |v: &[Vector<D>], k: usize| -> Vec<f64> { v.iter().map(|p| p[k]).collect() };
    let pos: Vec<Vec<f64>> = (0..D).map(|k| comp(s.pos, k)).collect();
    let vel: Vec<Vec<f64>> = (0..D).map(|k| comp(s.vel, k)).collect();
    let mut cols = vec![Column::U64(s.id), Column::U16(s.material)];
    cols.extend(pos.iter().map(|c| Column::F64(c)));
    cols.extend(vel.iter().map(|c| Column::F64(c)));
    cols.extend([
        Column::F64(s.mass),
        Column::F64(s.rho),
        Column::F64(s.u),
        Column::F64(s.pressure),
        Column::F64(s.sound_speed),
        Column::F64(s.h),
    ]);
    write_csv(path, &final_csv_header(D), &cols)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::test_util::TestDir;
    use proptest::prelude::*;

    fn fmt(v: f64) -> String {
        let mut b = Vec::new();
        write_f64(&mut b, v).unwrap();
        String::from_utf8(b).unwrap()
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(2000))]
        /// Every non-NaN f64 (normal, subnormal, ±0, ±inf) parses back to the same bits.
        #[test]
        fn f64_text_round_trips_bitwise(v in proptest::num::f64::ANY) {
            prop_assume!(!v.is_nan());
            let s = fmt(v);
            prop_assert_eq!(s.parse::<f64>().unwrap().to_bits(), v.to_bits(), "{}", s);
            prop_assert!(s.len() <= 24, "{} is long", s);
        }
    }

    #[test]
    fn f64_text_special_cases() {
        assert_eq!(fmt(0.1), "0.1");
        assert_eq!(fmt(-0.0), "-0");
        assert_eq!(fmt(1e-300), "1e-300");
        assert_eq!(fmt(f64::MAX), "1.7976931348623157e308");
        assert_eq!(fmt(f64::NAN), "NaN");
        assert_eq!(fmt(f64::INFINITY), "inf");
        assert!(fmt(f64::NAN).parse::<f64>().unwrap().is_nan());
    }

    fn read_rows(p: &Path) -> (Vec<String>, Vec<Vec<String>>) {
        let text = std::fs::read_to_string(p).unwrap();
        let mut lines = text.lines();
        let header = lines.next().unwrap().split(',').map(String::from).collect();
        let rows = lines
            .map(|l| l.split(',').map(String::from).collect())
            .collect();
        (header, rows)
    }

    #[test]
    fn final_csv_columns_for_each_dimension() {
        let d = TestDir::new("final");
        assert_eq!(
            final_csv_header(1).join(","),
            "id,material,x,vx,mass,rho,u,P,cs,h"
        );
        assert_eq!(
            final_csv_header(2).join(","),
            "id,material,x,y,vx,vy,mass,rho,u,P,cs,h"
        );
        assert_eq!(
            final_csv_header(3).join(","),
            "id,material,x,y,z,vx,vy,vz,mass,rho,u,P,cs,h"
        );
        let pos = [
            Vector::<3>::new(0.1, 0.2, 1.0 / 3.0),
            Vector::<3>::new(-1.0, 2e-30, 5.0),
        ];
        let vel = [
            Vector::<3>::new(7.0, 8.0, 9.0),
            Vector::<3>::new(-0.5, 0.25, 1e20),
        ];
        let f = |a: f64| [a, a + 0.1];
        let (m, r, u, pr, cs, h) = (f(1.0), f(2.0), f(3.0), f(4.0), f(5.0), f(6.0));
        let s = FinalState {
            id: &[10, u64::MAX],
            material: &[0, 65535],
            pos: &pos,
            vel: &vel,
            mass: &m,
            rho: &r,
            u: &u,
            pressure: &pr,
            sound_speed: &cs,
            h: &h,
        };
        let p = d.path().join("final.csv");
        write_final_csv(&p, &s).unwrap();
        let (header, rows) = read_rows(&p);
        assert_eq!(header.join(","), final_csv_header(3).join(","));
        assert_eq!(rows.len(), 2);
        assert_eq!(rows[1][0], "18446744073709551615");
        assert_eq!(rows[1][1], "65535");
        let col = |name: &str, row: usize| -> f64 {
            let k = header.iter().position(|h| h == name).unwrap();
            rows[row][k].parse().unwrap()
        };
        assert_eq!(col("z", 0).to_bits(), (1.0f64 / 3.0).to_bits());
        assert_eq!(col("y", 1).to_bits(), 2e-30f64.to_bits());
        assert_eq!(col("vz", 1), 1e20);
        assert_eq!(col("h", 1).to_bits(), (6.0f64 + 0.1).to_bits());
        assert_eq!(col("P", 0), 4.0);

        // 1-D: x and vx only.
        let pos1 = [Vector::<1>::new(0.5)];
        let vel1 = [Vector::<1>::new(-2.0)];
        let one = [1.0];
        let s1 = FinalState {
            id: &[0],
            material: &[1],
            pos: &pos1,
            vel: &vel1,
            mass: &one,
            rho: &one,
            u: &one,
            pressure: &one,
            sound_speed: &one,
            h: &one,
        };
        let p1 = d.path().join("final1.csv");
        write_final_csv(&p1, &s1).unwrap();
        assert_eq!(
            std::fs::read_to_string(&p1).unwrap(),
            "id,material,x,vx,mass,rho,u,P,cs,h\n0,1,0.5,-2,1,1,1,1,1,1\n"
        );
        // Length mismatch names the field.
        let bad = FinalState { h: &[], ..s1 };
        let e = write_final_csv(&p1, &bad).unwrap_err();
        assert!(e.to_string().contains("FinalState.h"), "{e}");
    }

    #[test]
    fn csv_rejects_bad_header_and_ragged_columns() {
        let d = TestDir::new("csvbad");
        let p = d.path().join("x.csv");
        assert!(write_csv(&p, &["a"], &[]).is_err());
        assert!(write_csv(&p, &["a,b"], &[Column::F64(&[1.0])]).is_err());
        let e = write_csv(
            &p,
            &["a", "b"],
            &[Column::F64(&[1.0]), Column::I64(&[1, 2])],
        )
        .unwrap_err();
        assert!(e.to_string().contains("columns[1] (`b`)"), "{e}");
        assert!(!p.exists());
    }
}
