//! # sph-io
//!
//! Everything fsisph writes to disk. All writers take plain slices (positions as
//! `&[Vector<D>]`, fields as `&[f64]`), so this crate does not depend on the hydro code.
//! Every file is written atomically through [`atomic_write`] (temporary file in the same
//! directory, `fsync`, rename), so a crash never leaves a half-written snapshot, summary or
//! checkpoint behind. Formats are described in `docs/output.md`.
//!
//! * **VTK XML snapshots** — [`write_vtu`] writes a `.vtu` (UnstructuredGrid with one
//!   `VTK_VERTEX` cell per particle, raw appended little-endian Float64, `header_type`
//!   UInt64) that ParaView, VisIt, pyvista and meshio open; [`Field`] describes a point-data
//!   array; [`PvdCollection`] / [`VtuSeries`] keep a `.pvd` time series up to date.
//! * **CSV** — [`write_csv`] with shortest round-trip float formatting, and
//!   [`write_final_csv`] for the project's `final.csv` contract
//!   (`id,material,x[,y,z],vx[,vy,vz],mass,rho,u,P,cs,h`).
//! * **Run summary** — [`RunSummary`] ⇄ `summary.json` ([`write_summary`], [`read_summary`]).
//! * **Checkpoints** — [`write_checkpoint`] / [`read_checkpoint`] for any serde type: a
//!   24-byte header (magic `FSISPHCK`, version, length, CRC-32) and a `postcard` payload,
//!   bitwise exact.
//! * **Field renders** — [`interpolate`] does the SPH interpolation
//!   A(x) = Σ_j (m_j/ρ_j) A_j W(|x − x_j|, h_j) (Shepard-normalised by default) onto a pixel
//!   grid, in parallel and deterministically; [`render_field`] and [`render_panels`] turn it
//!   into a PNG with a perceptual [`ColorMap`], a colour bar and a title, and several panels
//!   share one colour scale.
//! * **Plots** — [`plot_profile`] (1-D particle values with an exact solution) and
//!   [`plot_time_series`] (one line per series), drawn with plotters and the vendored DejaVu
//!   Sans font, so output is identical on every machine and needs no system fonts.
//!
//! ```
//! use sph_core::Vector;
//! use sph_io::*;
//! use sph_kernels::WendlandC4;
//!
//! let dir = std::env::temp_dir().join(format!("sph-io-doc-crate-{}", std::process::id()));
//! std::fs::create_dir_all(&dir).unwrap();
//!
//! // A 2-D 8 × 8 lattice of unit-density particles with a velocity field.
//! let dx = 0.125;
//! let pos: Vec<Vector<2>> = (0..64)
//!     .map(|k| Vector::<2>::new(((k % 8) as f64 + 0.5) * dx, ((k / 8) as f64 + 0.5) * dx))
//!     .collect();
//! let vel: Vec<Vector<2>> = pos.iter().map(|p| Vector::<2>::new(-p.y, p.x)).collect();
//! let mass = vec![dx * dx; 64];
//! let rho = vec![1.0; 64];
//! let h = vec![4.0 * dx; 64];
//!
//! // A snapshot series for ParaView.
//! let mut series = VtuSeries::new(&dir, "particles").unwrap();
//! series.write(0.0, &pos, &[Field::scalar("rho", &rho), Field::vector("v", &vel)]).unwrap();
//! assert_eq!(series.collection().entries().len(), 1);
//!
//! // A checkpoint round trip is bitwise exact.
//! write_checkpoint(dir.join("state.ck"), &(0.0f64, &pos)).unwrap();
//! let (t, back): (f64, Vec<Vector<2>>) = read_checkpoint(dir.join("state.ck")).unwrap();
//! assert_eq!((t, &back), (0.0, &pos));
//!
//! // A PNG of the speed.
//! let speed: Vec<f64> = vel.iter().map(|v| v.norm()).collect();
//! let field = SphField { pos: &pos, mass: &mass, rho: &rho, h: &h, values: &speed };
//! let opts = RenderOptions { width: 400, height: 300, title: "|v|".into(), ..Default::default() };
//! let info = render_field(dir.join("speed.png"), &field, &WendlandC4, &opts).unwrap();
//! assert!(info.range.0 < info.range.1);
//! std::fs::remove_dir_all(&dir).unwrap();
//! ```

mod atomic;
mod checkpoint;
mod csv;
mod error;
mod font;
mod image;
mod plot;
mod render;
pub mod scene;
mod summary;
#[cfg(test)]
mod test_util;
mod vtk;

pub use atomic::atomic_write;
pub use checkpoint::{
    CHECKPOINT_FORMAT_VERSION, CHECKPOINT_HEADER_LEN, CHECKPOINT_MAGIC, crc32, read_checkpoint,
    write_checkpoint,
};
pub use csv::{Column, FinalState, final_csv_header, write_csv, write_final_csv};
pub use error::IoError;
pub use image::RgbImage;
pub use plot::{
    EXACT_COLOUR, PARTICLE_COLOUR, PlotOptions, ProfilePlot, Series, plot_profile, plot_profiles,
    plot_scatter, plot_time_series, render_profile, render_profiles, render_scatter,
    render_time_series, render_time_series_with_reference, series_colour,
};
pub use render::{
    ColorMap, FieldGrid, GridSpec, MAX_PIXELS, OwnedField, Panel, PeriodicBox, PixelRect,
    RenderInfo, RenderOptions, Scale, SphField, contour_pixels, draw_contour, interpolate,
    render_field, render_panels, render_panels_image, with_periodic_images,
};
pub use summary::{RunSummary, read_summary, write_summary};
pub use vtk::{
    Field, PvdCollection, PvdEntry, VTK_VERTEX, VtuData, VtuSeries, read_vtu, write_vtu,
};
