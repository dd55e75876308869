//! The report's figures: Fig. 5 polar plots, Fig. 6 heatmap grids, Fig. 7 survival bars, line
//! plots of one-axis sweeps and training curves, drawn with `crate::plot` from the loaded tables.

use std::collections::BTreeSet;
use std::path::Path;

use crate::config::schema::CommandAxes;
use crate::plot::{
    draw_bar_chart, draw_curves, draw_heatmap_grid, draw_polar, panel_from_cells, BarChart,
    BarSeries, Colormap, Curve, CurveFigure, CurveMarker, HeatmapGrid, HeatmapRow, ImageFormat,
    PolarFigure, PolarLayout, PolarMark, PolarPoint, PolarSeries, RangeBox,
};

use super::dagger_rounds::RoundRow;
use super::error::ReportError;
use super::lateral::direction_means;
use super::params::ReportParams;
use super::policies::PolicyCatalog;
use super::summary::SummaryRow;
use super::training::TrainingRun;
use crate::stages::table::Episode;

/// Folder of the figures inside the stage output (and inside `results/<experiment>/`).
pub const FIGURE_DIR: &str = "figures";

/// Two commanded velocities closer than this are the same grid value.
const AXIS_TOL: f64 = 1e-6;

/// What a figure shows.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FigureKind {
    /// Fig. 6: ε and T_surv over (vx, vy), one panel per policy.
    Heatmap,
    /// Fig. 5: achieved velocity per commanded direction of a polar grid, one panel per policy.
    Polar,
    /// Fig. 7: survival % per policy in and out of distribution.
    SwitchingBars,
    /// T_surv or ε along a one-axis sweep.
    Sweep,
    /// Loss per epoch.
    TrainingCurves,
    /// DAgger: survival per round against the expert labels trained on.
    LearningCurve,
}

/// One drawn figure.
#[derive(Debug, Clone, PartialEq)]
pub struct FigureFile {
    /// What it shows.
    pub kind: FigureKind,
    /// Grid it belongs to (empty for training curves).
    pub grid: String,
    /// Caption for the report.
    pub caption: String,
    /// Written files relative to the output folder (`figures/x.png`, `figures/x.svg`).
    pub files: Vec<String>,
}

/// The figures drawn and the notes on those skipped.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Figures {
    /// Drawn figures, in report order.
    pub figures: Vec<FigureFile>,
    /// Why an expected figure was not drawn.
    pub notes: Vec<String>,
}

/// Everything the figures are drawn from.
pub struct FigureInputs<'a> {
    /// Stage params.
    pub params: &'a ReportParams,
    /// Colours and labels.
    pub catalog: &'a PolicyCatalog,
    /// Every episode.
    pub episodes: &'a [Episode],
    /// Summary pooled over gaits (one row per grid, policy, in/out of distribution).
    pub by_policy: &'a [SummaryRow],
    /// Training runs.
    pub runs: &'a [TrainingRun],
    /// The DAgger learning curve (empty without rounds).
    pub rounds: &'a [RoundRow],
}

/// A file-name-safe version of a grid or gait name.
pub fn file_safe(name: &str) -> String {
    let s: String = name
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '-' || c == '_' {
                c
            } else {
                '_'
            }
        })
        .collect();
    if s.is_empty() {
        "_".to_string()
    } else {
        s
    }
}

/// Sorted distinct values, merging values closer than [`AXIS_TOL`].
pub fn distinct_axis(values: impl IntoIterator<Item = f64>) -> Vec<f64> {
    let mut v: Vec<f64> = values.into_iter().filter(|x| x.is_finite()).collect();
    v.sort_by(f64::total_cmp);
    let mut out: Vec<f64> = Vec::with_capacity(v.len());
    for x in v {
        if out.last().is_none_or(|l| x - l > AXIS_TOL) {
            out.push(x);
        }
    }
    out
}

/// Draws every figure into `out/figures/`.
pub fn draw_figures(inputs: &FigureInputs<'_>, out: &Path) -> Result<Figures, ReportError> {
    let formats: Vec<ImageFormat> = inputs
        .params
        .plot
        .formats
        .iter()
        .map(|f| match f {
            crate::config::schema::PlotFormat::Png => ImageFormat::Png,
            crate::config::schema::PlotFormat::Svg => ImageFormat::Svg,
        })
        .collect();
    let drawer = Drawer {
        inputs,
        out,
        formats,
    };
    let mut figs = Figures::default();
    if drawer.formats.is_empty() {
        figs.notes
            .push("`plot.formats` is empty: no figure files were written.".to_string());
        return Ok(figs);
    }
    let grids: BTreeSet<&str> = inputs.episodes.iter().map(|e| e.grid.as_str()).collect();
    for grid in grids {
        drawer.grid_figures(grid, &mut figs)?;
    }
    drawer.training_curves(&mut figs)?;
    drawer.learning_curves(&mut figs)?;
    // Report order: the paper's figures first, then the extras.
    figs.figures.sort_by_key(|f| match f.kind {
        FigureKind::Polar => 0,
        FigureKind::Heatmap => 1,
        FigureKind::SwitchingBars => 2,
        FigureKind::Sweep => 3,
        FigureKind::TrainingCurves => 4,
        FigureKind::LearningCurve => 5,
    });
    Ok(figs)
}

struct Drawer<'a> {
    inputs: &'a FigureInputs<'a>,
    out: &'a Path,
    formats: Vec<ImageFormat>,
}

impl Drawer<'_> {
    fn relative(&self, written: &[std::path::PathBuf]) -> Vec<String> {
        written
            .iter()
            .map(|p| {
                p.strip_prefix(self.out)
                    .unwrap_or(p)
                    .components()
                    .map(|c| c.as_os_str().to_string_lossy().into_owned())
                    .collect::<Vec<_>>()
                    .join("/")
            })
            .collect()
    }

    fn stem(&self, name: &str) -> std::path::PathBuf {
        self.out.join(FIGURE_DIR).join(name)
    }

    fn grid_figures(&self, grid: &str, figs: &mut Figures) -> Result<(), ReportError> {
        let eps: Vec<&Episode> = self
            .inputs
            .episodes
            .iter()
            .filter(|e| e.grid == grid)
            .collect();
        let config = self.inputs.params.eval.get(grid);
        let mut gaits: Vec<String> = config.map(|g| g.gaits.clone()).unwrap_or_default();
        for e in &eps {
            if !gaits.contains(&e.gait) {
                gaits.push(e.gait.clone());
            }
        }
        gaits.retain(|g| eps.iter().any(|e| &e.gait == g));
        let switching =
            config.is_some_and(|g| g.switching.is_some()) || eps.iter().any(|e| e.switching);
        let (config_vx, config_vy) = match config.map(|g| g.axes()) {
            Some(CommandAxes::Polar { .. }) => {
                for gait in &gaits {
                    self.polar(grid, gait, &eps, figs)?;
                }
                if switching {
                    self.switching_bars(grid, figs)?;
                }
                return Ok(());
            }
            Some(CommandAxes::Cartesian { vx, vy }) => (vx, vy),
            None => (Vec::new(), Vec::new()),
        };
        let vx = distinct_axis(eps.iter().map(|e| e.vx).chain(config_vx));
        let vy = distinct_axis(eps.iter().map(|e| e.vy).chain(config_vy));
        match (vx.len() >= 2, vy.len() >= 2) {
            (true, true) => {
                for gait in &gaits {
                    self.heatmap(grid, gait, &vx, &vy, &eps, figs)?;
                }
            }
            (true, false) | (false, true) => {
                let (axis, values) = if vx.len() >= 2 {
                    ("vx", &vx)
                } else {
                    ("vy", &vy)
                };
                for gait in &gaits {
                    self.sweep(grid, gait, axis, values, &eps, figs)?;
                }
            }
            (false, false) => {
                if !switching {
                    figs.notes.push(format!(
                        "Grid `{grid}` commands a single velocity: no heatmap or sweep figure; \
                         see the tables."
                    ));
                }
            }
        }
        if switching {
            self.switching_bars(grid, figs)?;
        }
        Ok(())
    }

    fn heatmap(
        &self,
        grid: &str,
        gait: &str,
        vx: &[f64],
        vy: &[f64],
        eps: &[&Episode],
        figs: &mut Figures,
    ) -> Result<(), ReportError> {
        let catalog = self.inputs.catalog;
        let eps: Vec<&Episode> = eps.iter().copied().filter(|e| e.gait == gait).collect();
        let policies = catalog.ordered(eps.iter().map(|e| e.policy.as_str()));
        let panel = |policy: &str, value: fn(&Episode) -> f64| {
            panel_from_cells(
                vx,
                vy,
                eps.iter()
                    .filter(|e| e.policy == policy)
                    .map(|e| (e.vx, e.vy, value(e))),
            )
        };
        let t_max = eps.iter().map(|e| e.t_max).fold(0.0, f64::max);
        let rows = vec![
            HeatmapRow {
                metric: "scaled error ε".to_string(),
                colormap: Colormap::Viridis,
                range: None,
                panels: policies
                    .iter()
                    .map(|p| panel(p, |e| e.scaled_error))
                    .collect(),
            },
            HeatmapRow {
                metric: "T_surv [s]".to_string(),
                // As the paper's Fig. 6: yellow = survived long, purple = fell early.
                colormap: Colormap::Viridis,
                range: Some((0.0, t_max)),
                panels: policies.iter().map(|p| panel(p, |e| e.t_surv)).collect(),
            },
        ];
        let r = &self.inputs.params.rollout;
        let figure = HeatmapGrid {
            title: format!("{grid}: {gait}"),
            x_label: "vx [m/s]".to_string(),
            y_label: "vy [m/s]".to_string(),
            x_centers: vx.to_vec(),
            y_centers: vy.to_vec(),
            columns: policies.iter().map(|p| catalog.style(p).label).collect(),
            rows,
            outline: Some(RangeBox {
                x: (r.vx[0], r.vx[1]),
                y: (r.vy[0], r.vy[1]),
            }),
        };
        let stem = self.stem(&format!("heatmap_{}_{}", file_safe(grid), file_safe(gait)));
        let written = draw_heatmap_grid(&figure, &stem, &self.formats)?;
        figs.figures.push(FigureFile {
            kind: FigureKind::Heatmap,
            grid: grid.to_string(),
            caption: format!(
                "Grid `{grid}`, gait {gait}: scaled error ε (top) and survival time (bottom) per \
                 commanded (vx, vy), mean over episodes and seeds; red box: training range \
                 vx ∈ [{}, {}], vy ∈ [{}, {}] m/s; blank cells were not evaluated.",
                r.vx[0], r.vx[1], r.vy[0], r.vy[1]
            ),
            files: self.relative(&written),
        });
        Ok(())
    }

    /// Fig. 5. Each panel is one controller (the expert first); each ray is the mean achieved
    /// velocity vector (v̄x, v̄y) at one commanded direction, drawn at its own angle with its
    /// speed as length, over the commanded vectors as green rays. A policy that tracks a
    /// command puts its ray on the green one; one that cannot move sideways folds its rays
    /// onto the 0°/180° axis, so the lateral component the paper plots is each ray's height.
    /// Drawing the achieved vector rather than one scalar per command shows both the speed
    /// shortfall and the direction error in one picture.
    fn polar(
        &self,
        grid: &str,
        gait: &str,
        eps: &[&Episode],
        figs: &mut Figures,
    ) -> Result<(), ReportError> {
        let catalog = self.inputs.catalog;
        let owned: Vec<Episode> = eps
            .iter()
            .filter(|e| e.gait == gait)
            .map(|e| (*e).clone())
            .collect();
        let policies = catalog.ordered(owned.iter().map(|e| e.policy.as_str()));
        let mut reference: Vec<PolarPoint> = Vec::new();
        let series: Vec<PolarSeries> = policies
            .iter()
            .map(|p| {
                let style = catalog.style(p);
                let means = direction_means(&owned, grid, gait, p);
                for m in &means {
                    if !reference.iter().any(|r| {
                        (r.angle_deg - m.direction_deg).abs() < AXIS_TOL
                            && (r.radius - m.speed).abs() < AXIS_TOL
                    }) {
                        reference.push(PolarPoint {
                            angle_deg: m.direction_deg,
                            radius: m.speed,
                        });
                    }
                }
                PolarSeries {
                    label: style.label,
                    color: style.color,
                    mark: PolarMark::Rays,
                    points: means
                        .iter()
                        .map(|m| PolarPoint {
                            angle_deg: m.achieved[1].atan2(m.achieved[0]).to_degrees(),
                            radius: m.achieved[0].hypot(m.achieved[1]),
                        })
                        .collect(),
                }
            })
            .collect();
        let figure = PolarFigure {
            title: format!("{grid}: {gait}, achieved velocity per commanded direction"),
            radial_label: "mean achieved velocity [m/s], world x/y".to_string(),
            r_max: None,
            layout: PolarLayout::PanelPerSeries,
            reference: Some(PolarSeries {
                label: "commanded".to_string(),
                color: 0,
                mark: PolarMark::Rays,
                points: reference,
            }),
            series,
        };
        let stem = self.stem(&format!("polar_{}_{}", file_safe(grid), file_safe(gait)));
        let written = draw_polar(&figure, &stem, &self.formats)?;
        let r = &self.inputs.params.rollout;
        figs.figures.push(FigureFile {
            kind: FigureKind::Polar,
            grid: grid.to_string(),
            caption: format!(
                "Grid `{grid}`, gait {gait}: per controller, one ray per commanded direction \
                 from the centre to the mean achieved velocity (v̄x, v̄y) (over episodes and \
                 seeds); green: the commanded velocity. A ray on the green one tracks the \
                 command; its height is the achieved lateral velocity, so rays folded onto the \
                 0°/180° axis mean no lateral motion. Training range vx ∈ [{}, {}], vy ∈ [{}, {}] \
                 m/s.",
                r.vx[0], r.vx[1], r.vy[0], r.vy[1]
            ),
            files: self.relative(&written),
        });
        Ok(())
    }

    fn sweep(
        &self,
        grid: &str,
        gait: &str,
        axis: &str,
        values: &[f64],
        eps: &[&Episode],
        figs: &mut Figures,
    ) -> Result<(), ReportError> {
        let catalog = self.inputs.catalog;
        let eps: Vec<&Episode> = eps.iter().copied().filter(|e| e.gait == gait).collect();
        let policies = catalog.ordered(eps.iter().map(|e| e.policy.as_str()));
        let coord = |e: &Episode| if axis == "vx" { e.vx } else { e.vy };
        type Metric<'a> = (&'a str, &'a str, fn(&Episode) -> f64);
        let metrics: [Metric; 2] = [
            ("survival", "T_surv [s]", |e| e.t_surv),
            ("error", "scaled error ε", |e| e.scaled_error),
        ];
        for (slug, label, value) in metrics {
            let curves: Vec<Curve> = policies
                .iter()
                .map(|p| {
                    let style = catalog.style(p);
                    let points = values
                        .iter()
                        .map(|&v| {
                            let at: Vec<f64> = eps
                                .iter()
                                .filter(|e| e.policy == *p && (coord(e) - v).abs() <= AXIS_TOL)
                                .map(|e| value(e))
                                .collect();
                            (v, super::bootstrap::mean(at))
                        })
                        .collect();
                    Curve {
                        label: style.label,
                        color: style.color,
                        dashed: false,
                        marker: CurveMarker::None,
                        points,
                    }
                })
                .collect();
            let figure = CurveFigure {
                title: format!("{grid}: {gait}, {label} along {axis}"),
                x_label: format!("{axis} [m/s]"),
                y_label: label.to_string(),
                log_y: false,
                curves,
            };
            let stem = self.stem(&format!(
                "sweep_{}_{}_{slug}",
                file_safe(grid),
                file_safe(gait)
            ));
            match draw_curves(&figure, &stem, &self.formats) {
                Ok(written) => figs.figures.push(FigureFile {
                    kind: FigureKind::Sweep,
                    grid: grid.to_string(),
                    caption: format!(
                        "Grid `{grid}`, gait {gait}: {label} along the {axis} sweep, mean over \
                         episodes and seeds (a one-axis sweep, so a line plot instead of Fig. 6)."
                    ),
                    files: self.relative(&written),
                }),
                // All values missing (e.g. every ε NaN) is not a reason to fail the report.
                Err(crate::plot::PlotError::InvalidData { message, .. }) => figs.notes.push(
                    format!("Grid `{grid}`, gait {gait}: no {slug} sweep figure ({message})."),
                ),
                Err(e) => return Err(e.into()),
            }
        }
        Ok(())
    }

    fn switching_bars(&self, grid: &str, figs: &mut Figures) -> Result<(), ReportError> {
        let catalog = self.inputs.catalog;
        let rows: Vec<&SummaryRow> = self
            .inputs
            .by_policy
            .iter()
            .filter(|r| r.grid == grid)
            .collect();
        let mut groups: Vec<(bool, &str)> = Vec::new();
        for (flag, name) in [(true, "in distribution"), (false, "out of distribution")] {
            if rows.iter().any(|r| r.in_distribution == flag) {
                groups.push((flag, name));
            }
        }
        let policies = catalog.ordered(rows.iter().map(|r| r.policy.as_str()));
        let series = policies
            .iter()
            .map(|p| {
                let style = catalog.style(p);
                let cell = |flag: bool| {
                    rows.iter()
                        .find(|r| r.policy == *p && r.in_distribution == flag)
                        .copied()
                };
                BarSeries {
                    name: style.label,
                    color: style.color,
                    values: groups
                        .iter()
                        .map(|(f, _)| cell(*f).map_or(f64::NAN, |r| 100.0 * r.survival_rate))
                        .collect(),
                    intervals: Some(
                        groups
                            .iter()
                            .map(|(f, _)| {
                                cell(*f).map_or((f64::NAN, f64::NAN), |r| {
                                    (100.0 * r.survival_lo, 100.0 * r.survival_hi)
                                })
                            })
                            .collect(),
                    ),
                }
            })
            .collect();
        let chart = BarChart {
            title: format!("{grid}: survival with gait switching"),
            y_label: "survival [%]".to_string(),
            groups: groups.iter().map(|(_, n)| n.to_string()).collect(),
            series,
            // Room above 100 % for the value labels.
            y_range: Some((0.0, 112.0)),
            show_values: true,
        };
        let stem = self.stem(&format!("switching_{}", file_safe(grid)));
        let written = draw_bar_chart(&chart, &stem, &self.formats)?;
        figs.figures.push(FigureFile {
            kind: FigureKind::SwitchingBars,
            grid: grid.to_string(),
            caption: format!(
                "Grid `{grid}` (gait switching): share of episodes that survived T_max per policy, \
                 in and out of the training range, pooled over starting gaits; error bars: 95 % \
                 bootstrap interval over episodes and seeds."
            ),
            files: self.relative(&written),
        });
        Ok(())
    }

    fn training_curves(&self, figs: &mut Figures) -> Result<(), ReportError> {
        let runs = self.inputs.runs;
        if runs.is_empty() {
            figs.notes
                .push("No train outputs upstream: no training-curve figure.".to_string());
            return Ok(());
        }
        let catalog = self.inputs.catalog;
        let mut curves = Vec::new();
        for run in runs {
            if run.epochs.is_empty() {
                figs.notes.push(format!(
                    "Training run {} seed {} has no epochs in its curve table.",
                    run.policy, run.seed
                ));
                continue;
            }
            let style = catalog.style(&run.policy);
            for (what, dashed, loss) in [
                (
                    "val",
                    false,
                    run.epochs.iter().map(|e| (e.epoch, e.val_loss)).collect(),
                ),
                (
                    "train",
                    true,
                    run.epochs
                        .iter()
                        .map(|e| (e.epoch, e.train_loss))
                        .collect::<Vec<_>>(),
                ),
            ] {
                curves.push(Curve {
                    label: format!("{} {what}", style.label),
                    color: style.color,
                    dashed,
                    marker: CurveMarker::None,
                    points: loss,
                });
            }
        }
        if curves.is_empty() {
            return Ok(());
        }
        let losses: Vec<f64> = curves
            .iter()
            .flat_map(|c| c.points.iter().map(|p| p.1))
            .filter(|v| v.is_finite())
            .collect();
        let lo = losses.iter().copied().fold(f64::INFINITY, f64::min);
        let hi = losses.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        // A log axis only pays off when the loss falls by more than an order of magnitude.
        let log_y = lo > 0.0 && hi / lo > 20.0;
        let loss_name = serde_json::to_value(self.inputs.params.train.loss)
            .ok()
            .and_then(|v| v.as_str().map(str::to_string))
            .unwrap_or_default();
        let figure = CurveFigure {
            title: "Training curves".to_string(),
            x_label: "epoch".to_string(),
            y_label: format!("loss ({loss_name})"),
            log_y,
            curves,
        };
        let stem = self.stem("training_curves");
        match draw_curves(&figure, &stem, &self.formats) {
            Ok(written) => figs.figures.push(FigureFile {
                kind: FigureKind::TrainingCurves,
                grid: String::new(),
                caption: "Behaviour-cloning loss per epoch, one line per policy and seed: \
                          validation solid, training dashed."
                    .to_string(),
                files: self.relative(&written),
            }),
            Err(crate::plot::PlotError::InvalidData { message, .. }) => figs
                .notes
                .push(format!("No training-curve figure ({message}).")),
            Err(e) => return Err(e.into()),
        }
        Ok(())
    }

    /// One figure per grid with DAgger rounds: survival at T_max against the expert labels each
    /// round's policy was trained on, with its 95 % interval dashed.
    fn learning_curves(&self, figs: &mut Figures) -> Result<(), ReportError> {
        let grids: BTreeSet<&str> = self.inputs.rounds.iter().map(|r| r.grid.as_str()).collect();
        let catalog = self.inputs.catalog;
        for grid in grids {
            let rows: Vec<&RoundRow> = self
                .inputs
                .rounds
                .iter()
                .filter(|r| r.grid == grid)
                .collect();
            let policies: BTreeSet<&str> = rows.iter().map(|r| r.policy.as_str()).collect();
            let mut curves = Vec::new();
            for policy in policies {
                let style = catalog.style(policy);
                let points = |baseline: bool, pick: fn(&RoundRow) -> f64| -> Vec<(f64, f64)> {
                    rows.iter()
                        .filter(|r| r.policy == policy && r.bc_baseline == baseline)
                        .map(|r| (r.labels / 1000.0, 100.0 * pick(r)))
                        .collect()
                };
                curves.push(Curve {
                    label: style.label.clone(),
                    color: style.color,
                    dashed: false,
                    marker: CurveMarker::Dot,
                    points: points(false, |r| r.survival.0),
                });
                let bounds: [fn(&RoundRow) -> f64; 2] = [|r| r.survival.1, |r| r.survival.2];
                for bound in bounds {
                    curves.push(Curve {
                        label: format!("{} 95 % interval", style.label),
                        color: style.color,
                        dashed: true,
                        marker: CurveMarker::None,
                        points: points(false, bound),
                    });
                }
                let baseline = points(true, |r| r.survival.0);
                if !baseline.is_empty() {
                    // One point: BC on the last round's label count, from collect alone.
                    curves.push(Curve {
                        label: format!("{} BC on as many labels", style.label),
                        color: style.color,
                        dashed: false,
                        marker: CurveMarker::Cross,
                        points: baseline,
                    });
                }
            }
            let figure = CurveFigure {
                title: format!("DAgger rounds, grid {grid}"),
                x_label:
                    "expert labels trained on (thousands; one point per round, the first is BC)"
                        .to_string(),
                y_label: "survival at T_max (%)".to_string(),
                log_y: false,
                curves,
            };
            let stem = self.stem(&format!("dagger_{}", file_safe(grid)));
            match draw_curves(&figure, &stem, &self.formats) {
                Ok(written) => figs.figures.push(FigureFile {
                    kind: FigureKind::LearningCurve,
                    grid: grid.to_string(),
                    caption: format!(
                        "Grid `{grid}`: survival per DAgger round against the expert labels the \
                         round's policy was trained on (mean over seeds and episodes; dashed: \
                         95 % interval; a cross: behaviour cloning on as many labels from \
                         collect alone, when `[dagger] bc_baseline` is on)."
                    ),
                    files: self.relative(&written),
                }),
                Err(crate::plot::PlotError::InvalidData { message, .. }) => figs.notes.push(
                    format!("No learning-curve figure for `{grid}` ({message})."),
                ),
                Err(e) => return Err(e.into()),
            }
        }
        Ok(())
    }
}
