//! Pictures for nik: the workspace of an arm, target vs achieved paths,
//! training curves and heat maps, each written as both PNG and SVG.
//!
//! Every function writes `<dir>/<stem>.png` and `<dir>/<stem>.svg`
//! together through nik-fs (temporary names in `dir`, fsynced, then
//! renamed; a path that is not a regular file is refused) and returns both
//! paths; on error nothing new is left in `dir`. The `_into` variants
//! stage the two files into a caller's [`OutputSet`] instead, so a command
//! commits its pictures together with its other outputs. Text is rendered from the
//! DejaVu Sans font bundled in the binary (the `dejavu` crate, through
//! plotters' `ab_glyph` support), so drawing needs no system fonts and works
//! on a bare machine. The SVG files name the family `sans-serif` and leave
//! glyph rendering to the viewer.
//!
//! Input handling: an empty input, or one without a single finite value, is a
//! [`PlotError`]; individual non-finite points are skipped (a path or curve
//! is broken there rather than joined across the gap). Nothing here panics
//! on bad input.
//!
//! `cargo run --release -p nik-plot --example gallery -- DIR` writes one of
//! each figure from made-up data, for looking at.
//!
//! This crate draws; it must not depend on the data set, training or
//! inference crates (callers hand it plain numbers), and uses
//! `nik-kinematics` only for its [`Vec3`] type (and nik-fs to write).

mod chart;
mod colour_bar;
mod data;
mod heat_panels;
mod light;
mod render;
mod space;
mod style;

use std::path::{Path, PathBuf};

pub use heat_panels::{HeatCell, HeatPanel, HeatPanels, Outline};
pub use light::Camera;
pub use nik_fs::OutputSet;

/// A point in metres, world frame.
pub type Vec3 = nik_kinematics::Vec3;

/// The two files one figure was written to.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Written {
    pub png: PathBuf,
    pub svg: PathBuf,
}

/// Why a figure was not written. `figure` is `<dir>/<stem>` (the figure's
/// two files without their extensions); `file` is the one file concerned.
#[derive(Debug, thiserror::Error)]
pub enum PlotError {
    /// No data, or no finite data, where the figure needs some.
    #[error("{}.png/.svg: nothing to draw: {what}", figure.display())]
    Empty { figure: PathBuf, what: String },
    /// Inconsistent input (a heat-map panel of the wrong shape, a bad stem...).
    #[error("{}.png/.svg: {what}", figure.display())]
    Invalid { figure: PathBuf, what: String },
    /// plotters failed while drawing into memory.
    #[error("{}: drawing failed: {message}", file.display())]
    Draw { file: PathBuf, message: String },
    /// A figure file refused or not written by nik-fs (its message names
    /// the file and what it is, or the I/O error as its source).
    #[error(transparent)]
    Fs(#[from] nik_fs::FsError),
    /// The bundled font did not parse (a broken build, never bad input).
    #[error("the bundled DejaVu Sans font could not be registered with plotters")]
    Font,
}

/// Runs `stage` on a fresh output set and commits it: the figure's two
/// files appear together or not at all.
fn committed(
    stage: impl FnOnce(&mut OutputSet) -> Result<Written, PlotError>,
) -> Result<Written, PlotError> {
    let mut set = OutputSet::new();
    let written = stage(&mut set)?;
    set.commit()?;
    Ok(written)
}

/// One named curve of a line chart, points as `(x, y)`.
#[derive(Debug, Clone, PartialEq)]
pub struct Series {
    pub name: String,
    pub points: Vec<(f64, f64)>,
}

impl Series {
    /// A series from its name and points.
    pub fn new(name: impl Into<String>, points: Vec<(f64, f64)>) -> Series {
        Series {
            name: name.into(),
            points,
        }
    }
}

/// Seed Figure 2.1: the end-effector points of a data set as three
/// orthographic projections (x-y, x-z, y-z, equal metres per pixel on both
/// axes) and a 3-D view, in 2x2 panels of a 1600x1400 figure, with the arm
/// drawn at its home pose in every panel (the polyline through `arm`, e.g.
/// `Robot::joint_positions(home)`, joints marked).
///
/// Large clouds are thinned deterministically (well spread, not "every k-th
/// row", which aliases with grid-ordered data sets) to at most 60,000 points
/// in the PNG and 10,000 in the SVG (each a file element, drawn in all four
/// panels), keeping the files near 2 MB and 4 MB. `arm` may be empty (no arm drawn).
/// Errors: `points` empty or without a finite point; a bad `stem`; I/O.
pub fn workspace(
    points: &[Vec3],
    arm: &[Vec3],
    title: &str,
    dir: &Path,
    stem: &str,
) -> Result<Written, PlotError> {
    committed(|set| workspace_into(set, points, arm, title, dir, stem))
}

/// [`workspace`] staged into an output set (see [`OutputSet`]).
pub fn workspace_into(
    set: &mut OutputSet,
    points: &[Vec3],
    arm: &[Vec3],
    title: &str,
    dir: &Path,
    stem: &str,
) -> Result<Written, PlotError> {
    let base = render::figure_base(dir, stem)?;
    let fig = space::SpaceFigure::workspace(points, arm, title, &base)?;
    render::stage_figure(set, &fig, &base)
}

/// Seed Figure 5.3, light painting: a long exposure (1200x900) of the
/// tool's `trail` — light added along it, a warm halo round a white core,
/// on a dark background — with the arm faint at a few poses (`arms`, each
/// a polyline such as `Robot::joint_positions(q)`), seen along `camera`
/// (orthographic, z up, fitted to the picture) and `caption` lines below
/// (say where the camera stands). The SVG draws the glow as translucent
/// strokes. Errors: fewer than two finite trail points, a non-finite
/// camera, a bad `stem`; I/O.
pub fn light_painting_into(
    set: &mut OutputSet,
    trail: &[Vec3],
    arms: &[Vec<Vec3>],
    camera: Camera,
    caption: &[String],
    dir: &Path,
    stem: &str,
) -> Result<Written, PlotError> {
    let base = render::figure_base(dir, stem)?;
    let fig = light::LightFigure::new(trail, arms, camera, caption, &base)?;
    render::stage_figure(set, &fig, &base)
}

/// Seed Figures 4.1-4.3: the target path against the achieved one, in the
/// layout of [`workspace`] (three projections and a 3-D view), with a legend
/// and the start point marked. Paths are not assumed closed.
/// Errors: either path empty or without a finite point; a bad `stem`; I/O.
pub fn tracking(
    target: &[Vec3],
    achieved: &[Vec3],
    title: &str,
    dir: &Path,
    stem: &str,
) -> Result<Written, PlotError> {
    committed(|set| tracking_into(set, target, achieved, title, dir, stem))
}

/// [`tracking`] staged into an output set (see [`OutputSet`]).
pub fn tracking_into(
    set: &mut OutputSet,
    target: &[Vec3],
    achieved: &[Vec3],
    title: &str,
    dir: &Path,
    stem: &str,
) -> Result<Written, PlotError> {
    let base = render::figure_base(dir, stem)?;
    let fig = space::SpaceFigure::tracking(target, achieved, title, &base)?;
    render::stage_figure(set, &fig, &base)
}

/// A line chart (1200x700) of several series, e.g. loss and validation error
/// per epoch, or error along a path, with a legend. With `log_y` the y axis
/// is logarithmic and non-positive values are skipped like non-finite ones.
/// Errors: no series, or no usable point in any series; a bad `stem`; I/O.
pub fn lines(
    series: &[Series],
    title: &str,
    x_label: &str,
    y_label: &str,
    log_y: bool,
    dir: &Path,
    stem: &str,
) -> Result<Written, PlotError> {
    committed(|set| lines_into(set, series, title, x_label, y_label, log_y, dir, stem))
}

/// [`lines`] staged into an output set (see [`OutputSet`]).
#[allow(clippy::too_many_arguments)] // lines' arguments and the set
pub fn lines_into(
    set: &mut OutputSet,
    series: &[Series],
    title: &str,
    x_label: &str,
    y_label: &str,
    log_y: bool,
    dir: &Path,
    stem: &str,
) -> Result<Written, PlotError> {
    let base = render::figure_base(dir, stem)?;
    let panels = [chart::PanelInput {
        y_label,
        series,
        log_y,
    }];
    let fig = chart::LineFigure::new(&panels, title, x_label, &base)?;
    render::stage_figure(set, &fig, &base)
}

/// Several line charts stacked vertically, sharing one x axis (range and
/// label, shown under the bottom panel), e.g. train/validation loss in one
/// panel and validation joint error in the next. Each panel is
/// `(y label, series, log_y)`. Errors: no panels, or a panel without a
/// usable point; a bad `stem`; I/O.
pub fn line_panels(
    panels: &[(String, Vec<Series>, bool)],
    title: &str,
    x_label: &str,
    dir: &Path,
    stem: &str,
) -> Result<Written, PlotError> {
    committed(|set| line_panels_into(set, panels, title, x_label, dir, stem))
}

/// [`line_panels`] staged into an output set (see [`OutputSet`]).
pub fn line_panels_into(
    set: &mut OutputSet,
    panels: &[(String, Vec<Series>, bool)],
    title: &str,
    x_label: &str,
    dir: &Path,
    stem: &str,
) -> Result<Written, PlotError> {
    let base = render::figure_base(dir, stem)?;
    let inputs: Vec<chart::PanelInput<'_>> = panels
        .iter()
        .map(|(y, s, log)| chart::PanelInput {
            y_label: y,
            series: s,
            log_y: *log,
        })
        .collect();
    let fig = chart::LineFigure::new(&inputs, title, x_label, &base)?;
    render::stage_figure(set, &fig, &base)
}

/// Seed Figure 4.4: annotated heat maps of the same rows and columns, one
/// panel or several side by side (e.g. one per optimizer; `columns` panels
/// a row, about square by default), all on one colour scale (viridis,
/// logarithmic with `log_colour`) with one colour bar, so panels compare
/// at a glance. Each cell writes its [`HeatCell::lines`] centred; cells
/// whose value cannot be coloured are grey, [`HeatCell::hatched`] ones are
/// hatched, and [`Outline`]s frame cells; a legend under the panels names
/// the outlines and the hatching. Colour-bar ticks read like `1.0e-6`.
/// Errors: no panels, rows or columns, a panel of the wrong shape, an
/// outline outside the panels, no colourable value in any panel; a bad
/// `stem`; I/O.
pub fn heat_panels(fig: &HeatPanels<'_>, dir: &Path, stem: &str) -> Result<Written, PlotError> {
    let base = render::figure_base(dir, stem)?;
    let fig = heat_panels::PanelsFigure::new(fig, &base)?;
    render::write_figure(&fig, &base)
}
