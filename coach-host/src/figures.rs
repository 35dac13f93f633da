//! Figures of a coach's training and evaluation, after the Coach-RL paper's: the learning curves
//! ("accumulated rewards"), the formations played against each opponent ("action distribution")
//! and penalties against goal difference ("penalties–goals"), plus what the paper does not
//! show: the trainer's losses, values, TD targets and reward terms ([`training_diagnostics`]).
//!
//! Every figure is written twice, as `STEM.png` and `STEM.svg`, titled, with labelled axes and a
//! legend wherever there are several series. Each function returns the files it wrote; a figure
//! with no data writes no file, says so on standard error and returns an empty list.
//!
//! Training logs are the JSONL files `coach train` writes (one `EpisodeLog` object a line);
//! [`read_log`] keeps the fields the figures use and ignores the others.

use std::ffi::OsString;
use std::path::{Path, PathBuf};

use plotters::coord::Shift;
use plotters::coord::cartesian::Cartesian2d;
use plotters::coord::types::RangedCoordf64;
use plotters::prelude::*;

use crate::outcome::{MatchOutcome, top_formations};

mod diagnostics;
mod error;
mod training_log;

pub use diagnostics::{DIAGNOSTICS_SIZE, has_diagnostics, training_diagnostics};
use error::Drawn;
pub use error::{DrawError, FigureError};
pub use training_log::{EpisodeEntry, MOVING_AVERAGE_WINDOW, TermsEntry, moving_average, parse_log, read_log};

/// The charts of these figures: f64 on both axes.
type Chart<'a, DB> = ChartContext<'a, DB, Cartesian2d<RangedCoordf64, RangedCoordf64>>;

/// The boxed legend of a chart's labelled series, at `position`.
fn draw_legend<'a, DB: DrawingBackend + 'a>(chart: &mut Chart<'a, DB>, position: SeriesLabelPosition) -> Drawn
where
    DB::ErrorType: 'static,
{
    chart
        .configure_series_labels()
        .position(position)
        .label_font((FONT, 13))
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK.mix(0.5))
        .draw()?;
    Ok(())
}

/// Size in pixels of the one-panel figures.
pub const FIGURE_SIZE: (u32, u32) = (800, 500);

/// Size in pixels of the learning curves (two panels, one above the other).
pub const CURVES_SIZE: (u32, u32) = (800, 640);

const FONT: &str = "sans-serif";

/// The tab10 palette: distinct colours for up to ten series, then they repeat.
const COLOURS: [RGBColor; 10] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(214, 39, 40),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(127, 127, 127),
    RGBColor(188, 189, 34),
    RGBColor(23, 190, 207),
];

fn colour(i: usize) -> RGBColor {
    COLOURS[i % COLOURS.len()]
}

/// `stem` with `.ext` appended (a dot in the stem stays part of the name).
fn with_suffix(stem: &Path, ext: &str) -> PathBuf {
    let mut name = OsString::from(stem.as_os_str());
    name.push(".");
    name.push(ext);
    PathBuf::from(name)
}

/// A figure that draws itself on any plotters backend.
trait Figure {
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Drawn
    where
        DB::ErrorType: 'static;
}

fn write_figure(stem: &Path, size: (u32, u32), figure: &impl Figure) -> Result<Vec<PathBuf>, FigureError> {
    if let Some(dir) = stem.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).map_err(|cause| FigureError::CreateDir { path: dir.into(), cause })?;
    }
    let png = with_suffix(stem, "png");
    let root = BitMapBackend::new(&png, size).into_drawing_area();
    let drawn = figure.draw(&root).and_then(|()| Ok(root.present()?));
    drawn.map_err(|cause| FigureError::Draw { path: png.clone(), cause })?;
    drop(root);
    let svg = with_suffix(stem, "svg");
    let root = SVGBackend::new(&svg, size).into_drawing_area();
    let drawn = figure.draw(&root).and_then(|()| Ok(root.present()?));
    drawn.map_err(|cause| FigureError::Draw { path: svg.clone(), cause })?;
    drop(root);
    Ok(vec![png, svg])
}

/// A tick label: the whole number at a whole value, nothing between (counts have no halves).
fn whole(v: &f64) -> String {
    let r = v.round();
    if (v - r).abs() > 1e-6 * r.abs().max(1.0) {
        String::new()
    } else if r == 0.0 {
        "0".to_string()
    } else {
        format!("{r:.0}")
    }
}

/// A range that holds every value with a margin, and is never empty.
fn padded_range(values: impl Iterator<Item = f64>, margin: f64) -> std::ops::Range<f64> {
    let (lo, hi) = values.fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| (lo.min(v), hi.max(v)));
    if !lo.is_finite() {
        return 0.0..1.0;
    }
    let pad = ((hi - lo) * margin).max(0.5);
    (lo - pad)..(hi + pad)
}

struct Curves<'a> {
    runs: Vec<(&'a str, Vec<&'a EpisodeEntry>)>,
}

impl Curves<'_> {
    fn panel<DB: DrawingBackend>(
        &self,
        area: &DrawingArea<DB, Shift>,
        y_desc: &str,
        value: fn(&EpisodeEntry) -> f64,
        legend: bool,
    ) -> Drawn
    where
        DB::ErrorType: 'static,
    {
        let episodes = self.runs.iter().flat_map(|(_, e)| e.iter().map(|e| f64::from(e.episode)));
        let x_max = episodes.fold(1.0, f64::max) + 1.0;
        let y = padded_range(self.runs.iter().flat_map(|(_, e)| e.iter().map(|e| value(e))), 0.05);
        let mut chart = ChartBuilder::on(area)
            .margin(10)
            .x_label_area_size(35)
            .y_label_area_size(70)
            .build_cartesian_2d(0.0..x_max, y.clone())?;
        chart
            .configure_mesh()
            .x_desc("episode")
            .y_desc(y_desc)
            .x_label_formatter(&whole)
            .y_label_formatter(&whole)
            .label_style((FONT, 14))
            .draw()?;
        if y.start < 0.0 && y.end > 0.0 {
            chart.draw_series(LineSeries::new([(0.0, 0.0), (x_max, 0.0)], BLACK.mix(0.4)))?;
        }
        for (i, (name, entries)) in self.runs.iter().enumerate() {
            let c = colour(i);
            let xs: Vec<f64> = entries.iter().map(|e| f64::from(e.episode)).collect();
            let ys: Vec<f64> = entries.iter().map(|e| value(e)).collect();
            chart
                .draw_series(LineSeries::new(xs.iter().copied().zip(ys.iter().copied()), c.mix(0.25)))?
                .label(format!("{name}, each episode"))
                .legend(move |(x, y)| PathElement::new([(x, y), (x + 20, y)], c.mix(0.25)));
            let mean = moving_average(&ys, MOVING_AVERAGE_WINDOW);
            chart
                .draw_series(LineSeries::new(xs.iter().copied().zip(mean), c.stroke_width(2)))?
                .label(format!("{name}, mean of the last {MOVING_AVERAGE_WINDOW}"))
                .legend(move |(x, y)| PathElement::new([(x, y), (x + 20, y)], c.stroke_width(2)));
        }
        if !legend {
            return Ok(());
        }
        draw_legend(&mut chart, SeriesLabelPosition::LowerRight)
    }
}

impl Figure for Curves<'_> {
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Drawn
    where
        DB::ErrorType: 'static,
    {
        root.fill(&WHITE)?;
        let names: Vec<&str> = self.runs.iter().map(|(n, _)| *n).collect();
        let title = format!("Learning curves: {}", names.join(", "));
        let body = root.titled(&title, (FONT, 22))?;
        let panels = body.split_evenly((2, 1));
        self.panel(&panels[0], "episode return", |e| e.episode_return, true)?;
        self.panel(&panels[1], "goal difference (for − against)", |e| e.goal_difference() as f64, false)?;
        Ok(())
    }
}

/// The learning curves of one or more training runs (`(name, episodes)`, one colour each) in one
/// figure: episode return above, goal difference below, each episode faint and the trailing mean
/// of [`MOVING_AVERAGE_WINDOW`] episodes bold, against the episode number. Writes `STEM.png` and
/// `STEM.svg`, or nothing when no run has an episode.
pub fn learning_curves(runs: &[(&str, &[EpisodeEntry])], stem: &Path) -> Result<Vec<PathBuf>, FigureError> {
    let runs: Vec<(&str, Vec<&EpisodeEntry>)> = runs
        .iter()
        .filter(|(_, e)| !e.is_empty())
        .map(|(name, entries)| {
            let mut sorted: Vec<&EpisodeEntry> = entries.iter().collect();
            sorted.sort_by_key(|e| e.episode);
            (*name, sorted)
        })
        .collect();
    if runs.is_empty() {
        eprintln!("no training episodes: the learning curves {} are not written", stem.display());
        return Ok(Vec::new());
    }
    write_figure(stem, CURVES_SIZE, &Curves { runs })
}

/// Width of one opponent's group of bars in x units (the axis is integer so that it can carry
/// one labelled tick per opponent).
const GROUP: i32 = 1000;

struct Actions<'a> {
    policy: &'a str,
    groups: Vec<(&'a str, Vec<(String, f64)>)>,
}

impl Figure for Actions<'_> {
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Drawn
    where
        DB::ErrorType: 'static,
    {
        root.fill(&WHITE)?;
        let n = self.groups.len();
        let bars = self.groups.iter().map(|(_, top)| top.len()).max().unwrap_or(1).max(1);
        let highest = self.groups.iter().flat_map(|(_, top)| top.iter().map(|t| t.1)).fold(0.0, f64::max);
        let centres: Vec<i32> = (0..n as i32).map(|g| g * GROUP + GROUP / 2).collect();
        let names: Vec<&str> = self.groups.iter().map(|(name, _)| *name).collect();
        let mut chart = ChartBuilder::on(root)
            .caption(format!("Formations played by {}", self.policy), (FONT, 22))
            .margin(12)
            .x_label_area_size(40)
            .y_label_area_size(60)
            .build_cartesian_2d(
                (0..n as i32 * GROUP).with_key_points(centres),
                0.0..(highest * 1.15).clamp(0.05, 1.1),
            )?;
        chart
            .configure_mesh()
            .disable_x_mesh()
            .x_desc("opponent")
            .y_desc("share of the policy's frames")
            .x_label_formatter(&|x| names.get((x / GROUP) as usize).map_or_else(String::new, |s| s.to_string()))
            .y_label_formatter(&|y| if *y <= 1.0 + 1e-9 { format!("{:.0}%", y * 100.0) } else { String::new() })
            .label_style((FONT, 14))
            .draw()?;
        let width = GROUP * 4 / 5 / bars as i32;
        let gap = width / 20;
        let label = (FONT, 13).into_font().into_text_style(root).pos(plotters::style::text_anchor::Pos::new(
            plotters::style::text_anchor::HPos::Center,
            plotters::style::text_anchor::VPos::Bottom,
        ));
        for (g, (_, top)) in self.groups.iter().enumerate() {
            let left = g as i32 * GROUP + GROUP / 2 - width * top.len() as i32 / 2;
            for (j, (formation, share)) in top.iter().enumerate() {
                let x0 = left + width * j as i32;
                let c = colour(j);
                chart.draw_series([Rectangle::new([(x0 + gap, 0.0), (x0 + width - gap, *share)], c.filled())])?;
                chart.draw_series([Text::new(formation.clone(), (x0 + width / 2, *share), label.clone())])?;
            }
        }
        Ok(())
    }
}

/// The action distribution: for each opponent (`(name, matches)`), a group of bars for the `top`
/// formations the policy played most, as shares of its frames, each bar labelled with the
/// formation's letters (colour = rank in its group). Opponents without any frame are left out;
/// writes nothing when none is left.
pub fn action_distribution(
    opponents: &[(&str, &[MatchOutcome])],
    top: usize,
    policy: &str,
    stem: &Path,
) -> Result<Vec<PathBuf>, FigureError> {
    let groups: Vec<(&str, Vec<(String, f64)>)> = opponents
        .iter()
        .map(|(name, outcomes)| (*name, top_formations(outcomes, top)))
        .filter(|(_, t)| !t.is_empty())
        .collect();
    if groups.is_empty() || top == 0 {
        eprintln!("no formation frames: the action distribution {} is not written", stem.display());
        return Ok(Vec::new());
    }
    write_figure(stem, FIGURE_SIZE, &Actions { policy, groups })
}

/// Horizontal offset of match `i` of opponent `o`, in (−0.2, 0.2): the golden-ratio sequence,
/// so that matches with equal counts stay visible side by side.
fn jitter(o: usize, i: usize) -> f64 {
    let t = (i as f64 * 0.618_033_988_75 + o as f64 * 0.29) % 1.0;
    0.4 * (t - 0.5)
}

struct PenaltiesGoals<'a> {
    policy: &'a str,
    opponents: Vec<(&'a str, &'a [MatchOutcome])>,
}

impl Figure for PenaltiesGoals<'_> {
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Drawn
    where
        DB::ErrorType: 'static,
    {
        root.fill(&WHITE)?;
        let all = || self.opponents.iter().flat_map(|(_, o)| o.iter());
        let x_max = all().map(|o| f64::from(o.penalties)).fold(0.0, f64::max) + 0.5;
        let y = padded_range(all().map(|o| f64::from(o.team_goals) - f64::from(o.opponent_goals)), 0.08);
        let mut chart = ChartBuilder::on(root)
            .caption(format!("Penalties and goal difference, {}", self.policy), (FONT, 22))
            .margin(12)
            .x_label_area_size(40)
            .y_label_area_size(70)
            .build_cartesian_2d(-0.5..x_max, y.clone())?;
        chart
            .configure_mesh()
            .x_desc("penalties committed by the policy in the match (points spread ±0.2)")
            .y_desc("goal difference (for − against)")
            .x_label_formatter(&whole)
            .y_label_formatter(&whole)
            .label_style((FONT, 14))
            .draw()?;
        if y.start < 0.0 && y.end > 0.0 {
            chart.draw_series(LineSeries::new([(-0.5, 0.0), (x_max, 0.0)], BLACK.mix(0.4)))?;
        }
        for (k, (name, outcomes)) in self.opponents.iter().enumerate() {
            let style = colour(k).mix(0.75).filled();
            let points = outcomes.iter().enumerate().map(|(i, o)| {
                let diff = f64::from(o.team_goals) - f64::from(o.opponent_goals);
                Circle::new((f64::from(o.penalties) + jitter(k, i), diff), 4, style)
            });
            chart
                .draw_series(points)?
                .label(format!("v {name} ({} matches)", outcomes.len()))
                .legend(move |(x, y)| Circle::new((x + 10, y), 4, style));
        }
        draw_legend(&mut chart, SeriesLabelPosition::UpperRight)
    }
}

/// Penalties committed against goal difference, one point per match, one colour per opponent
/// (`(name, matches)`). Writes nothing when there is no match.
pub fn penalties_goals(
    opponents: &[(&str, &[MatchOutcome])],
    policy: &str,
    stem: &Path,
) -> Result<Vec<PathBuf>, FigureError> {
    let opponents: Vec<(&str, &[MatchOutcome])> = opponents.iter().filter(|(_, o)| !o.is_empty()).copied().collect();
    if opponents.is_empty() {
        eprintln!("no matches: the penalties–goals figure {} is not written", stem.display());
        return Ok(Vec::new());
    }
    write_figure(stem, FIGURE_SIZE, &PenaltiesGoals { policy, opponents })
}

#[cfg(test)]
mod tests;
