//! `E`: copy what the view on screen shows into an [`Export`] and write it in a background
//! job; the message line says where it went (or why it could not).

use std::time::SystemTime;

use super::{App, Mode};
use crate::tui::export::{
    folder_for, ExponentData, Export, ExportView, SpectrumData, TrajectoryData,
};
use crate::tui::job::{Job, JobError, JobId, JobKind, Output};

impl App {
    /// The directory export folders go into.
    pub fn export_dir(&self) -> &std::path::Path {
        self.options
            .export_dir
            .as_deref()
            .unwrap_or(&self.options.save_dir)
    }

    /// The preset an export writes: the current parameters, control and start state with the
    /// loaded preset's run settings.
    pub fn preset_to_export(&self) -> crate::preset::Preset {
        let mut p = self.preset_to_save();
        p.control = self.editor.effective_control();
        p.x0 = self.editor.start();
        p
    }

    /// What the dashboard's panes show: every trajectory (the many-trajectories mode's each),
    /// the spectrum and the running exponents.
    fn dashboard_view(&self) -> ExportView {
        let traces = self.live.traces();
        let ts = self.section_period();
        let multi = &traces.multi;
        let trajectories = if multi.on && !multi.lanes.is_empty() {
            multi
                .lanes
                .iter()
                .map(|l| {
                    TrajectoryData::new(
                        (format!("-{}", l.id + 1), format!("trajectory {}", l.id + 1)),
                        l.phase.iter(),
                        l.phase_tau.iter(),
                        l.section.iter(),
                        l.section_count,
                        multi.tau,
                        ts,
                    )
                })
                .collect()
        } else {
            vec![TrajectoryData::new(
                (String::new(), String::new()),
                traces.phase.iter(),
                traces.phase_tau.iter(),
                traces.section.iter(),
                traces.section_count,
                self.live.tau(),
                ts,
            )]
        };
        let spectrum = traces.spectrum_data.as_ref().map(|s| SpectrumData {
            observable: s.observable,
            freq_over_eta: s.spectrum.freq_over_eta.clone(),
            power_db: s.spectrum.power_db.clone(),
        });
        let expected_sum = self
            .live
            .control_status()
            .and_then(|s| s.mean_divergence)
            .unwrap_or(-self.editor.params().c);
        let exponents = (!traces.lyapunov.is_empty()).then(|| ExponentData {
            series: traces.lyapunov.clone(),
            error: traces
                .estimate
                .as_ref()
                .and_then(|e| e.checked_error().ok()),
            expected_sum,
        });
        ExportView::Dashboard {
            trajectories,
            spectrum,
            exponents,
        }
    }

    /// `E`: export the view on screen (the dashboard's panes, the basin map or the
    /// bifurcation diagram) into a new folder, written by a background job.
    pub fn export(&mut self) {
        if self.export.is_some() {
            self.message
                .info("an export is being written; E again once it is done");
            return;
        }
        let view = match self.mode {
            Mode::Basins => match self.basins.shown_map() {
                Some(m) => ExportView::Basins(m.clone()),
                None => {
                    self.message
                        .error("nothing to export yet: the basin map is being computed");
                    return;
                }
            },
            Mode::Bifurcation => match &self.bifurcation {
                Some(b) if b.received() > 0 => ExportView::Bifurcation {
                    param: b.param(),
                    observable: b.observable(),
                    columns: b.columns().iter().flatten().cloned().collect(),
                },
                _ => {
                    self.message
                        .error("nothing to export yet: no column of the sweep has finished");
                    return;
                }
            },
            _ => self.dashboard_view(),
        };
        let export = Export {
            preset: self.preset_to_export(),
            base: self.preset.clone(),
            view,
            format: self.options.export_format,
            folder: folder_for(self.export_dir(), &self.preset.name, SystemTime::now()),
        };
        let folder = export.folder.display().to_string();
        match Job::spawn(JobKind::Export, self.inbox.sender(), move |_| {
            export
                .write()
                .map(|w| Output::Export {
                    folder: w.folder,
                    files: w.files,
                })
                .map_err(|e| e.to_string())
        }) {
            Ok(job) => {
                self.export = Some(job);
                self.message.info(format!("exporting to {folder}/ …"));
            }
            Err(e) => self
                .message
                .error(format!("could not start the export: {e}")),
        }
    }

    /// The export job `id` ended: say where its files went, or why they could not be written.
    pub(super) fn export_finished(&mut self, id: JobId, result: Result<Output, JobError>) -> bool {
        if self.export.as_ref().map(Job::id) != Some(id) {
            return false;
        }
        self.export = None;
        match result {
            Ok(Output::Export { folder, files }) => {
                let names: Vec<String> = files
                    .iter()
                    .filter_map(|f| f.file_name().map(|n| n.to_string_lossy().into_owned()))
                    .collect();
                self.message.info(format!(
                    "exported {} files to {}/: {}",
                    names.len(),
                    folder.display(),
                    names.join(" ")
                ));
            }
            Ok(_) => {}
            Err(JobError::Failed(e) | JobError::Panicked(e)) => {
                self.message.error(format!("export failed: {e}"))
            }
        }
        true
    }
}
