//! Output of a run: snapshots, `final.csv`, PNG renders and plots, and reading a CSV or a
//! checkpoint back for `fsisph render`.

use crate::RunError;
use sph_core::{Dim, Dimension, Particles, Vector};
use sph_io::scene::RENDER_FIELDS;
use sph_io::{
    Field, FinalState, PeriodicBox, PlotOptions, ProfilePlot, RenderOptions, Series, SphField,
    VtuSeries, plot_profile, render_field, with_periodic_images, write_final_csv,
};
use sph_kernels::{Kernel, KernelKind};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// A particle state as columns: positions (dimension `dim`) and named scalar fields (the
/// `final.csv` columns `id`, `material`, `vx`.., `mass`, `rho`, `u`, `P`, `cs`, `h`).
#[derive(Debug, Clone, PartialEq)]
pub struct StateColumns {
    /// Spatial dimension.
    pub dim: usize,
    /// Positions, `dim` components each.
    pub pos: Vec<Vec<f64>>,
    /// Named columns.
    pub fields: BTreeMap<String, Vec<f64>>,
}

impl StateColumns {
    /// The columns of a particle state with its pressure and sound speed.
    pub fn from_particles<const D: usize>(p: &Particles<D>, pressure: &[f64], cs: &[f64]) -> Self {
        let mut fields = BTreeMap::new();
        fields.insert("id".into(), p.id().iter().map(|&i| i as f64).collect());
        fields.insert(
            "material".into(),
            p.material().iter().map(|m| f64::from(m.0)).collect(),
        );
        for (a, name) in ["vx", "vy", "vz"].iter().enumerate().take(D) {
            fields.insert((*name).into(), p.vel().iter().map(|v| v[a]).collect());
        }
        fields.insert("mass".into(), p.mass().to_vec());
        fields.insert("rho".into(), p.rho().to_vec());
        fields.insert("u".into(), p.u().to_vec());
        fields.insert("P".into(), pressure.to_vec());
        fields.insert("cs".into(), cs.to_vec());
        fields.insert("h".into(), p.h().to_vec());
        Self {
            dim: D,
            pos: p.pos().iter().map(|x| x.as_slice().to_vec()).collect(),
            fields,
        }
    }

    /// Number of particles.
    pub fn len(&self) -> usize {
        self.pos.len()
    }

    /// True if there are no particles.
    pub fn is_empty(&self) -> bool {
        self.pos.is_empty()
    }

    fn col(&self, name: &str) -> Result<&[f64], String> {
        self.fields
            .get(name)
            .map(Vec::as_slice)
            .ok_or_else(|| format!("column `{name}` is missing"))
    }

    /// Values of a render field (one of [`RENDER_FIELDS`]): `v` is |v| (signed vx in 1-D).
    pub fn values(&self, field: &str) -> Result<Vec<f64>, String> {
        Ok(match field {
            "rho" | "u" | "cs" | "h" | "mass" => self.col(field)?.to_vec(),
            "p" => self.col("P")?.to_vec(),
            "v" => {
                let comps: Vec<&[f64]> = ["vx", "vy", "vz"][..self.dim]
                    .iter()
                    .map(|c| self.col(c))
                    .collect::<Result<_, _>>()?;
                if self.dim == 1 {
                    comps[0].to_vec()
                } else {
                    (0..self.len())
                        .map(|i| comps.iter().map(|c| c[i] * c[i]).sum::<f64>().sqrt())
                        .collect()
                }
            }
            _ => {
                return Err(format!(
                    "field `{field}` is not one of {}",
                    RENDER_FIELDS.join(", ")
                ));
            }
        })
    }
}

/// Read a CSV written in the `final.csv` contract (header `id,material,x[,y,z],...`).
pub fn read_state_csv(path: &Path) -> Result<StateColumns, RunError> {
    let bad = |message: String| RunError::BadFile {
        path: path.to_path_buf(),
        message,
    };
    let text = std::fs::read_to_string(path).map_err(|e| bad(e.to_string()))?;
    let mut lines = text.lines();
    let header: Vec<&str> = lines
        .next()
        .ok_or_else(|| bad("empty file".into()))?
        .split(',')
        .collect();
    let dim = ["x", "y", "z"]
        .iter()
        .filter(|c| header.contains(c))
        .count();
    if dim == 0 || header.first() != Some(&"id") {
        return Err(bad(format!(
            "header `{}` is not a final.csv header (`id,material,x[,y,z],vx[,vy,vz],mass,rho,u,P,cs,h`)",
            header.join(",")
        )));
    }
    let mut cols: Vec<Vec<f64>> = vec![Vec::new(); header.len()];
    for (k, line) in lines.enumerate() {
        let cells: Vec<&str> = line.split(',').collect();
        if cells.len() != header.len() {
            return Err(bad(format!(
                "line {}: {} cells, expected {}",
                k + 2,
                cells.len(),
                header.len()
            )));
        }
        for (c, cell) in cells.iter().enumerate() {
            let v: f64 = cell
                .trim()
                .parse()
                .map_err(|_| bad(format!("line {}: `{cell}` is not a number", k + 2)))?;
            cols[c].push(v);
        }
    }
    let mut fields = BTreeMap::new();
    for (name, col) in header.iter().zip(cols) {
        fields.insert((*name).to_string(), col);
    }
    let axes: Vec<&Vec<f64>> = ["x", "y", "z"][..dim].iter().map(|a| &fields[*a]).collect();
    let n = axes[0].len();
    let pos = (0..n)
        .map(|i| axes.iter().map(|c| c[i]).collect())
        .collect();
    Ok(StateColumns { dim, pos, fields })
}

/// Read a `.vtu` snapshot (as written by a run's `[output] formats = ["vtu"]`) into the
/// columns of [`read_state_csv`]: `rho`, `P`, `u`, `cs`, `h`, `mass`, `id`, `material` and
/// `vx[, vy, vz]`. The dimension is the one the points span (`sph_io::VtuData::dimension`).
pub fn read_state_vtu(path: &Path) -> Result<StateColumns, RunError> {
    let bad = |message: String| RunError::BadFile {
        path: path.to_path_buf(),
        message,
    };
    let v = sph_io::read_vtu(path).map_err(|e| bad(e.to_string()))?;
    let dim = v.dimension();
    let mut fields = BTreeMap::new();
    for (vtu, col) in [
        ("rho", "rho"),
        ("pressure", "P"),
        ("u", "u"),
        ("sound_speed", "cs"),
        ("h", "h"),
        ("mass", "mass"),
        ("id", "id"),
        ("material", "material"),
    ] {
        match v.array(vtu) {
            Some((1, data)) => {
                fields.insert(col.to_string(), data.to_vec());
            }
            Some((c, _)) => {
                return Err(bad(format!("array `{vtu}` has {c} components, expected 1")));
            }
            None if matches!(vtu, "rho" | "h" | "mass") => {
                return Err(bad(format!("no `{vtu}` array (needed to render)")));
            }
            None => {}
        }
    }
    if let Some((3, vel)) = v.array("velocity") {
        for (a, name) in ["vx", "vy", "vz"].iter().enumerate().take(dim) {
            fields.insert((*name).into(), vel.chunks_exact(3).map(|c| c[a]).collect());
        }
    }
    Ok(StateColumns {
        dim,
        pos: v.points.iter().map(|p| p[..dim].to_vec()).collect(),
        fields,
    })
}

/// The simulated time of a snapshot file from the `.pvd` collection beside it (`None` if
/// there is none or it does not list the file).
pub fn snapshot_time(path: &Path) -> Option<f64> {
    let dir = path.parent()?;
    let name = path.file_name()?.to_string_lossy().into_owned();
    let pvd = std::fs::read_dir(dir)
        .ok()?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .find(|p| p.extension().is_some_and(|e| e == "pvd"))?;
    let c = sph_io::PvdCollection::open(pvd).ok()?;
    c.entries().iter().find(|e| e.file == name).map(|e| e.time)
}

/// The simulation box of a run, any dimension: where maps are drawn and which axes wrap.
#[derive(Debug, Clone, PartialEq)]
pub struct DomainBox {
    /// Lower corner.
    pub lo: Vec<f64>,
    /// Upper corner.
    pub hi: Vec<f64>,
    /// Periodic axes.
    pub periodic: Vec<bool>,
}

impl DomainBox {
    /// From a simulation domain; `None` for an open (unbounded) domain.
    pub fn of<const D: usize>(d: &sph_neighbors::Domain<D>) -> Option<Self> {
        // `Domain::open()` is the degenerate box lo = hi = 0.
        let bounded =
            (0..D).all(|a| d.lo[a].is_finite() && d.hi[a].is_finite() && d.lo[a] < d.hi[a]);
        bounded.then(|| Self {
            lo: d.lo.iter().copied().collect(),
            hi: d.hi.iter().copied().collect(),
            periodic: d.periodic.to_vec(),
        })
    }

    /// As a [`PeriodicBox`] of dimension `D` (`None` if the dimensions differ).
    pub fn periodic_box<const D: usize>(&self) -> Option<PeriodicBox<D>> {
        (self.lo.len() == D && self.hi.len() == D && self.periodic.len() == D).then(|| {
            PeriodicBox {
                lo: std::array::from_fn(|a| self.lo[a]),
                hi: std::array::from_fn(|a| self.hi[a]),
                periodic: std::array::from_fn(|a| self.periodic[a]),
            }
        })
    }
}

/// Draw `field` of a state to a PNG: a kernel-interpolated map in 2-D/3-D (a z = 0 slice in
/// 3-D), a profile plot (optionally with the exact curve) in 1-D. With a `domain` that has
/// periodic axes the map covers the box and the particles near a periodic face contribute
/// across it (their periodic images), as in the simulation.
pub fn render_state(
    state: &StateColumns,
    field: &str,
    kernel: KernelKind,
    path: &Path,
    title: &str,
    exact: Option<&[(f64, f64)]>,
    domain: Option<&DomainBox>,
) -> Result<(), RunError> {
    let values = state.values(field).map_err(|message| RunError::BadFile {
        path: path.to_path_buf(),
        message,
    })?;
    match state.dim {
        1 => {
            let x: Vec<f64> = state.pos.iter().map(|p| p[0]).collect();
            let plot = ProfilePlot {
                x: &x,
                y: &values,
                label: "particles",
                exact: exact.map(|points| Series {
                    label: "exact",
                    points,
                }),
            };
            let opts = PlotOptions {
                title: title.to_string(),
                y_label: field.to_string(),
                ..Default::default()
            };
            plot_profile(path, &plot, &opts)?;
        }
        2 => render_map::<2>(state, &values, kernel, path, title, field, domain)?,
        _ => render_map::<3>(state, &values, kernel, path, title, field, domain)?,
    }
    Ok(())
}

fn render_map<const D: usize>(
    state: &StateColumns,
    values: &[f64],
    kernel: KernelKind,
    path: &Path,
    title: &str,
    field: &str,
    domain: Option<&DomainBox>,
) -> Result<(), RunError>
where
    Dim<D>: Dimension<D>,
    KernelKind: Kernel<D>,
{
    let pos: Vec<Vector<D>> = state
        .pos
        .iter()
        .map(|p| Vector::<D>::from_column_slice(p))
        .collect();
    let get = |name: &str| {
        state.fields.get(name).ok_or_else(|| RunError::BadFile {
            path: path.to_path_buf(),
            message: format!("column `{name}` is missing"),
        })
    };
    let f = SphField {
        pos: &pos,
        mass: get("mass")?,
        rho: get("rho")?,
        h: get("h")?,
        values,
    };
    let wrap = domain
        .and_then(DomainBox::periodic_box::<D>)
        .filter(PeriodicBox::any);
    let opts = RenderOptions {
        title: title.to_string(),
        colorbar_label: field.to_string(),
        bounds: wrap.as_ref().and_then(PeriodicBox::bounds),
        ..Default::default()
    };
    match &wrap {
        Some(bx) => render_field(
            path,
            &with_periodic_images(&f, &kernel, bx).view(),
            &kernel,
            &opts,
        )?,
        None => render_field(path, &f, &kernel, &opts)?,
    };
    Ok(())
}

/// Write `final.csv` (or a CSV snapshot) of a particle state.
pub fn write_state_csv<const D: usize>(
    path: &Path,
    p: &Particles<D>,
    pressure: &[f64],
    cs: &[f64],
) -> Result<(), RunError>
where
    Dim<D>: Dimension<D>,
{
    let material: Vec<u16> = p.material().iter().map(|m| m.0).collect();
    write_final_csv(
        path,
        &FinalState {
            id: p.id(),
            material: &material,
            pos: p.pos(),
            vel: p.vel(),
            mass: p.mass(),
            rho: p.rho(),
            u: p.u(),
            pressure,
            sound_speed: cs,
            h: p.h(),
        },
    )?;
    Ok(())
}

/// Append a VTU snapshot to the series; returns its path.
pub fn write_vtu_snapshot<const D: usize>(
    series: &mut VtuSeries,
    time: f64,
    p: &Particles<D>,
    pressure: &[f64],
    cs: &[f64],
) -> Result<PathBuf, RunError>
where
    Dim<D>: Dimension<D>,
{
    let id: Vec<f64> = p.id().iter().map(|&i| i as f64).collect();
    let material: Vec<f64> = p.material().iter().map(|m| f64::from(m.0)).collect();
    let fields = [
        Field::scalar("rho", p.rho()),
        Field::scalar("pressure", pressure),
        Field::scalar("u", p.u()),
        Field::scalar("sound_speed", cs),
        Field::scalar("h", p.h()),
        Field::scalar("mass", p.mass()),
        Field::scalar("id", &id),
        Field::scalar("material", &material),
        Field::vector("velocity", p.vel()),
    ];
    Ok(series.write(time, p.pos(), &fields)?)
}
