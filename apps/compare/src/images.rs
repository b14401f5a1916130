//! The comparison images: the field side by side (or overlaid profiles in 1-D) and one
//! time-series plot per diagnostic.

use crate::CompareError;
use crate::diagnostics::Diagnostics;
use fsisph_runner::{DomainBox, StateColumns};
use sph_core::{Dim, Dimension, Vector};
use sph_io::{
    OwnedField, Panel, PeriodicBox, PlotOptions, RenderOptions, Series, SphField, draw_contour,
    interpolate, plot_profiles, render_panels_image, render_time_series_with_reference,
    with_periodic_images,
};
use sph_kernels::{Kernel, KernelKind};
use std::collections::BTreeMap;
use std::path::Path;

/// Width in pixels of each panel's map (the image adds margins and the colour bar).
pub const PANEL_MAP_WIDTH: u32 = 400;

/// Colour of the material boundary: pure red appears in none of the colour maps, so the
/// line stays visible on any field value.
pub const BOUNDARY_COLOUR: [u8; 3] = [255, 0, 0];

/// Size of a side-by-side image of `panels` maps of a region with height/width `aspect`:
/// each map [`PANEL_MAP_WIDTH`] wide (and `aspect` times as high, kept between 200 and 900
/// pixels so that a tall water column or a flat slab still fits a screen), plus the margins,
/// title, labels and colour bar of `sph_io::render_panels`. The width is always
/// `412 · panels + 140`.
///
/// ```
/// assert_eq!(compare::comparison_image_size(3, 1.0), (3 * 412 + 140, 400 + 82));
/// assert_eq!(compare::comparison_image_size(1, 0.01).1, 200 + 82);
/// ```
pub fn comparison_image_size(panels: usize, aspect: f64) -> (u32, u32) {
    let n = panels.max(1) as u32;
    // sph-io layout: 12 px margins between and around maps, 34 title, 24 labels, and a
    // 128 px colour-bar column (gap 16, bar 20, ticks 80, margin 12).
    let width = n * (PANEL_MAP_WIDTH + 12) + 12 + 128;
    let aspect = if aspect.is_finite() && aspect > 0.0 {
        aspect
    } else {
        1.0
    };
    let map_h = (f64::from(PANEL_MAP_WIDTH) * aspect)
        .round()
        .clamp(200.0, 900.0) as u32;
    (width, map_h + 12 + 34 + 24 + 12)
}

/// One finished run's final state, with its panel label.
#[derive(Debug, Clone)]
pub struct RunState {
    /// Panel label (`"SPH"`, ...).
    pub label: String,
    /// The state read from `final.csv`.
    pub state: StateColumns,
}

/// Draw `field` of every run to `path`: in 2-D/3-D (the z = 0 slice) one panel per run,
/// kernel-interpolated with `kernel`, ONE shared colour scale, and the material boundaries
/// in [`BOUNDARY_COLOUR`] when there is more than one material; in 1-D one profile plot
/// with the runs as points and `exact` (if given) as a line. With a `domain` that has
/// periodic axes the panels cover the box and particles contribute across periodic faces.
pub fn render_comparison(
    path: &Path,
    runs: &[RunState],
    field: &str,
    kernel: KernelKind,
    title: &str,
    exact: Option<&[(f64, f64)]>,
    domain: Option<&DomainBox>,
) -> Result<(), CompareError> {
    let dim = runs.first().map_or(0, |r| r.state.dim);
    if let Some(r) = runs.iter().find(|r| r.state.dim != dim) {
        return Err(CompareError::File {
            path: path.to_path_buf(),
            message: format!(
                "run {} is {}-D but the first run is {dim}-D",
                r.label, r.state.dim
            ),
        });
    }
    let values = runs
        .iter()
        .map(|r| {
            r.state.values(field).map_err(|message| CompareError::File {
                path: path.to_path_buf(),
                message: format!("{}: {message}", r.label),
            })
        })
        .collect::<Result<Vec<_>, _>>()?;
    match dim {
        1 => {
            let pts: Vec<Vec<(f64, f64)>> = runs
                .iter()
                .zip(&values)
                .map(|(r, v)| {
                    r.state
                        .pos
                        .iter()
                        .map(|p| p[0])
                        .zip(v.iter().copied())
                        .collect()
                })
                .collect();
            let series: Vec<Series<'_>> = runs
                .iter()
                .zip(&pts)
                .map(|(r, p)| Series {
                    label: &r.label,
                    points: p,
                })
                .collect();
            let exact = exact.map(|points| Series {
                label: "exact",
                points,
            });
            let opts = PlotOptions {
                width: 900,
                height: 600,
                title: title.to_string(),
                y_label: field.to_string(),
                ..Default::default()
            };
            plot_profiles(path, &series, exact, &opts)?;
            Ok(())
        }
        2 => render_maps::<2>(path, runs, &values, field, kernel, title, domain),
        3 => render_maps::<3>(path, runs, &values, field, kernel, title, domain),
        _ => Err(CompareError::File {
            path: path.to_path_buf(),
            message: "no runs to draw".into(),
        }),
    }
}

struct Columns<const D: usize> {
    pos: Vec<Vector<D>>,
    material: Vec<f64>,
}

fn render_maps<const D: usize>(
    path: &Path,
    runs: &[RunState],
    values: &[Vec<f64>],
    field: &str,
    kernel: KernelKind,
    title: &str,
    domain: Option<&DomainBox>,
) -> Result<(), CompareError>
where
    Dim<D>: Dimension<D>,
    KernelKind: Kernel<D>,
{
    let wrap = domain
        .and_then(DomainBox::periodic_box::<D>)
        .filter(PeriodicBox::any);
    let missing = |label: &str, name: &str| CompareError::File {
        path: path.to_path_buf(),
        message: format!("{label}: final.csv has no column `{name}`"),
    };
    fn col<'r>(
        r: &'r RunState,
        name: &str,
        missing: impl Fn(&str, &str) -> CompareError,
    ) -> Result<&'r [f64], CompareError> {
        r.state
            .fields
            .get(name)
            .map(Vec::as_slice)
            .ok_or_else(|| missing(&r.label, name))
    }
    let cols: Vec<Columns<D>> = runs
        .iter()
        .map(|r| {
            Ok(Columns {
                pos: r
                    .state
                    .pos
                    .iter()
                    .map(|p| Vector::<D>::from_column_slice(p))
                    .collect(),
                material: col(r, "material", missing)?.to_vec(),
            })
        })
        .collect::<Result<_, CompareError>>()?;
    // Each run's particles plus, in a periodic box, their images across the periodic faces
    // (the material column travels with them for the boundary contour).
    let imaged: Vec<(OwnedField<D>, Vec<f64>)> = runs
        .iter()
        .zip(&cols)
        .zip(values)
        .map(|((r, c), v)| {
            let base = SphField {
                pos: &c.pos,
                mass: col(r, "mass", missing)?,
                rho: col(r, "rho", missing)?,
                h: col(r, "h", missing)?,
                values: v,
            };
            // Without a periodic box this is a plain copy.
            let bx = wrap.unwrap_or(PeriodicBox {
                lo: [0.0; D],
                hi: [0.0; D],
                periodic: [false; D],
            });
            let with =
                |values: &[f64]| with_periodic_images(&SphField { values, ..base }, &kernel, &bx);
            let field = with(v);
            let material = with(&c.material).values;
            Ok((field, material))
        })
        .collect::<Result<_, CompareError>>()?;
    let panels: Vec<Panel<'_, D>> = runs
        .iter()
        .zip(&imaged)
        .map(|(r, (f, _))| Panel {
            label: &r.label,
            field: f.view(),
        })
        .collect();
    // The image follows the region's aspect ratio (square pixels in sph-io's layout): the
    // periodic box, else the particles' extent.
    let bounds = wrap.as_ref().and_then(PeriodicBox::bounds);
    let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
    if let Some(b) = bounds {
        (lo, hi) = ([b[0], b[2]], [b[1], b[3]]);
    } else {
        for c in &cols {
            for p in &c.pos {
                for a in 0..2 {
                    lo[a] = lo[a].min(p[a]);
                    hi[a] = hi[a].max(p[a]);
                }
            }
        }
    }
    let aspect = (hi[1] - lo[1]) / (hi[0] - lo[0]);
    let (width, height) = comparison_image_size(runs.len(), aspect);
    let opts = RenderOptions {
        width,
        height,
        title: title.to_string(),
        colorbar_label: field.to_string(),
        bounds,
        ..Default::default()
    };
    let (mut img, info) = render_panels_image(&panels, &kernel, &opts)?;
    // Material boundary: the 0.5 contour of the interpolated indicator of each material
    // (of the first only when there are two, whose boundary is the same line).
    let mut materials: Vec<f64> = cols.iter().flat_map(|c| c.material.clone()).collect();
    materials.sort_by(f64::total_cmp);
    materials.dedup();
    if materials.len() > 1 {
        let outlined = if materials.len() == 2 {
            &materials[..1]
        } else {
            &materials[..]
        };
        for ((p, (_, mat)), rect) in panels.iter().zip(&imaged).zip(&info.panels) {
            for &m in outlined {
                let indicator: Vec<f64> = mat.iter().map(|&k| f64::from(k == m)).collect();
                let f = SphField {
                    values: &indicator,
                    ..p.field
                };
                let grid = interpolate(&f, &kernel, &info.grid, true)?;
                draw_contour(&mut img, rect, &grid, 0.5, BOUNDARY_COLOUR)?;
            }
        }
    }
    img.write_png(path)?;
    Ok(())
}

/// File name of the plot of diagnostic `name`: characters other than ASCII letters, digits,
/// `_`, `-` and `.` become `_`, and a name in `reserved` (the field image, the reports) gets
/// the prefix `diagnostic_`, so no diagnostic overwrites another output.
///
/// ```
/// assert_eq!(compare::diagnostic_file_name("mixing layer", &["rho"]), "mixing_layer.png");
/// assert_eq!(compare::diagnostic_file_name("rho", &["rho"]), "diagnostic_rho.png");
/// ```
pub fn diagnostic_file_name(name: &str, reserved: &[&str]) -> String {
    let clean: String = name
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || matches!(c, '_' | '-' | '.') {
                c
            } else {
                '_'
            }
        })
        .collect();
    if reserved.contains(&clean.as_str()) {
        format!("diagnostic_{clean}.png")
    } else {
        format!("{clean}.png")
    }
}

/// One time-series plot per diagnostic column found in any run (one line per run that has
/// the column, shared axes, legend) into `dir`, with the scene's `[output] references` value
/// of that column, if any, as a black horizontal line. Returns diagnostic name → file name.
pub fn plot_diagnostics(
    dir: &Path,
    scene: &str,
    runs: &[(String, Option<Diagnostics>)],
    reserved: &[&str],
    references: &BTreeMap<String, f64>,
) -> Result<BTreeMap<String, String>, CompareError> {
    let mut names: Vec<&String> = Vec::new();
    for d in runs.iter().filter_map(|(_, d)| d.as_ref()) {
        for n in &d.names {
            if !names.contains(&n) {
                names.push(n);
            }
        }
    }
    let mut out = BTreeMap::new();
    for name in names {
        let pts: Vec<(&str, Vec<(f64, f64)>)> = runs
            .iter()
            .filter_map(|(label, d)| Some((label.as_str(), d.as_ref()?.points(name)?)))
            .filter(|(_, p)| !p.is_empty())
            .collect();
        if pts.is_empty() {
            continue;
        }
        let series: Vec<Series<'_>> = pts
            .iter()
            .map(|(label, p)| Series { label, points: p })
            .collect();
        let opts = PlotOptions {
            width: 800,
            height: 500,
            title: format!("{scene}: {name}"),
            x_label: "t".into(),
            y_label: name.clone(),
            ..Default::default()
        };
        let file = diagnostic_file_name(name, reserved);
        let (t0, t1) = pts
            .iter()
            .flat_map(|(_, p)| p.iter().map(|q| q.0))
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), t| {
                (a.min(t), b.max(t))
            });
        let ref_label = references.get(name).map(|v| format!("reference {v}"));
        let ref_points: Vec<(f64, f64)> = references
            .get(name)
            .map(|v| vec![(t0, *v), (t1, *v)])
            .unwrap_or_default();
        let reference = ref_label.as_deref().map(|label| Series {
            label,
            points: &ref_points,
        });
        render_time_series_with_reference(&series, reference, &opts)?.write_png(dir.join(&file))?;
        out.insert(name.clone(), file);
    }
    Ok(out)
}
