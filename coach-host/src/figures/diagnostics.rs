//! What a trainer's updates did, episode by episode: the losses, the values it gave the actions
//! it learned from beside their TD targets, and the return term by term. A run whose values drift
//! away from their targets, or whose return comes from the potential term alone while goals stay
//! flat, shows it here before an evaluation does.

use std::path::{Path, PathBuf};

use plotters::coord::Shift;
use plotters::prelude::*;

use super::training_log::{EpisodeEntry, MOVING_AVERAGE_WINDOW, moving_average};
use super::{Drawn, FONT, Figure, FigureError, colour, draw_legend, padded_range, write_figure};

/// Size in pixels of the diagnostics (three panels, one above the other).
pub const DIAGNOSTICS_SIZE: (u32, u32) = (800, 900);

type Series = (&'static str, fn(&EpisodeEntry) -> Option<f64>);

const LOSSES: [Series; 3] = [
    ("loss (critic's for DDPG)", |e| e.loss),
    ("actor loss", |e| e.actor_loss),
    ("second critic's loss", |e| e.second_critic_loss),
];
const VALUES: [Series; 2] = [("Q(s, a) of sampled actions", |e| e.value_mean), ("TD target", |e| e.td_target_mean)];
const TERMS: [Series; 5] = [
    ("ball potential", |e| e.reward_terms.map(|t| t.potential)),
    ("goals", |e| e.reward_terms.map(|t| t.goals)),
    ("penalties", |e| e.reward_terms.map(|t| t.penalties)),
    ("attack faults", |e| e.reward_terms.map(|t| t.faults)),
    ("role changes", |e| e.reward_terms.map(|t| t.role_changes)),
];

struct Diagnostics<'a> {
    name: &'a str,
    entries: Vec<&'a EpisodeEntry>,
}

impl Diagnostics<'_> {
    /// The trailing mean of each series that has values, against the episode.
    fn curves(&self, series: &[Series]) -> Vec<(&'static str, Vec<(f64, f64)>)> {
        series
            .iter()
            .filter_map(|(label, value)| {
                let points: Vec<(f64, f64)> =
                    self.entries.iter().filter_map(|e| value(e).map(|v| (f64::from(e.episode), v))).collect();
                if points.is_empty() {
                    return None;
                }
                let ys: Vec<f64> = points.iter().map(|p| p.1).collect();
                let mean = moving_average(&ys, MOVING_AVERAGE_WINDOW);
                Some((*label, points.iter().map(|p| p.0).zip(mean).collect()))
            })
            .collect()
    }

    fn panel<DB: DrawingBackend>(&self, area: &DrawingArea<DB, Shift>, y_desc: &str, series: &[Series]) -> Drawn
    where
        DB::ErrorType: 'static,
    {
        let curves = self.curves(series);
        let x_max = self.entries.iter().map(|e| f64::from(e.episode)).fold(1.0, f64::max) + 1.0;
        let y = padded_range(curves.iter().flat_map(|(_, c)| c.iter().map(|p| p.1)), 0.05);
        let mut chart = ChartBuilder::on(area)
            .margin(10)
            .x_label_area_size(35)
            .y_label_area_size(70)
            .build_cartesian_2d(0.0..x_max, y.clone())?;
        chart.configure_mesh().x_desc("episode").y_desc(y_desc).label_style((FONT, 14)).draw()?;
        if y.start < 0.0 && y.end > 0.0 {
            chart.draw_series(LineSeries::new([(0.0, 0.0), (x_max, 0.0)], BLACK.mix(0.4)))?;
        }
        for (i, (label, points)) in curves.iter().enumerate() {
            let c = colour(i);
            chart
                .draw_series(LineSeries::new(points.iter().copied(), c.stroke_width(2)))?
                .label(*label)
                .legend(move |(x, y)| PathElement::new([(x, y), (x + 20, y)], c.stroke_width(2)));
        }
        if curves.is_empty() {
            return Ok(());
        }
        draw_legend(&mut chart, SeriesLabelPosition::UpperRight)
    }
}

impl Figure for Diagnostics<'_> {
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Drawn
    where
        DB::ErrorType: 'static,
    {
        root.fill(&WHITE)?;
        let title = format!("Training diagnostics: {} (mean of the last {MOVING_AVERAGE_WINDOW} episodes)", self.name);
        let body = root.titled(&title, (FONT, 20))?;
        let panels = body.split_evenly((3, 1));
        self.panel(&panels[0], "loss", &LOSSES)?;
        self.panel(&panels[1], "value", &VALUES)?;
        self.panel(&panels[2], "return by term", &TERMS)?;
        Ok(())
    }
}

/// Whether `entries` carry the update and reward-term figures (logs written before whole-match
/// training do not).
pub fn has_diagnostics(entries: &[EpisodeEntry]) -> bool {
    entries.iter().any(|e| e.value_mean.is_some() || e.reward_terms.is_some())
}

/// The training diagnostics of one run: losses above, the mean Q-value (or critic value) of the
/// sampled actions beside the mean TD target in the middle, and the episode return term by term
/// below, each as the trailing mean of [`MOVING_AVERAGE_WINDOW`] episodes. Writes `STEM.png` and
/// `STEM.svg`, or nothing (with a note) when the log has no such figures.
pub fn training_diagnostics(name: &str, entries: &[EpisodeEntry], stem: &Path) -> Result<Vec<PathBuf>, FigureError> {
    if !has_diagnostics(entries) {
        eprintln!("{name}: the log has no update figures; the diagnostics {} are not written", stem.display());
        return Ok(Vec::new());
    }
    let mut sorted: Vec<&EpisodeEntry> = entries.iter().collect();
    sorted.sort_by_key(|e| e.episode);
    write_figure(stem, DIAGNOSTICS_SIZE, &Diagnostics { name, entries: sorted })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::figures::training_log::TermsEntry;

    fn entry(episode: u32, with_figures: bool) -> EpisodeEntry {
        let v = f64::from(episode);
        EpisodeEntry {
            episode,
            opponent: "balanced".into(),
            episode_return: v,
            goals_for: 1,
            goals_against: 0,
            penalties: 0,
            loss: Some(1.0 / (1.0 + v)),
            actor_loss: None,
            second_critic_loss: None,
            value_mean: with_figures.then_some(0.1 * v),
            td_target_mean: with_figures.then_some(0.1 * v + 0.05),
            reward_terms: with_figures.then_some(TermsEntry {
                potential: v,
                goals: 1.0,
                penalties: -0.35,
                faults: 0.0,
                role_changes: -0.02,
            }),
        }
    }

    #[test]
    fn the_diagnostics_are_drawn_from_a_log_with_update_figures() {
        let dir = std::env::temp_dir().join(format!("coach-diagnostics-{}", std::process::id()));
        let entries: Vec<EpisodeEntry> = (0..80).map(|e| entry(e, true)).collect();
        let files = training_diagnostics("ddqn", &entries, &dir.join("diagnostics-ddqn")).unwrap();
        assert_eq!(files.len(), 2);
        for f in &files {
            assert!(std::fs::metadata(f).unwrap().len() > 1000, "{}", f.display());
        }
        let svg = std::fs::read_to_string(&files[1]).unwrap();
        for label in ["TD target", "ball potential", "attack faults"] {
            assert!(svg.contains(label), "no {label} in the figure");
        }
        let old: Vec<EpisodeEntry> = (0..5).map(|e| entry(e, false)).collect();
        assert!(training_diagnostics("old", &old, &dir.join("diagnostics-old")).unwrap().is_empty());
        std::fs::remove_dir_all(&dir).ok();
    }
}
