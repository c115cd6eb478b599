//! `pendulab spectrum`: power spectrum of β (or v for rotating motion), frequency over η.

use clap::{Args, ValueEnum};

use crate::analysis::{choose_observable, power_spectrum, sample_stride, Observable, Spectrum};
use crate::cli::budget::SAMPLE_BYTES;
use crate::cli::common::{positive_count, CommonArgs, IntegratorArg};
use crate::cli::output::{
    check_outputs, csv_num, num, print_json, Columns, FigureArgs, Format, Out, OutputArgs,
};
use crate::cli::progress::{Progress, PROGRESS_STRIDE};
use crate::cli::provenance;
use crate::cli::simulate::{check_history, sample_count, sample_estimate, time_history};
use crate::error::Result;
use crate::plot::figures::SpectrumFigure;
use crate::preset::Preset;

#[derive(Debug, Args)]
pub struct SpectrumArgs {
    #[command(flatten)]
    pub common: CommonArgs,
    /// Samples per section period (must divide steps per period; the nearest divisor is used).
    #[arg(long, default_value_t = 20, value_parser = positive_count)]
    pub samples_per_period: usize,
    /// Signal: β, v, or auto (v when β rotates by more than a turn over the window).
    #[arg(long, value_enum, default_value_t = ObservableChoice::Auto)]
    pub observable: ObservableChoice,
    /// Write CSV here instead of standard output.
    #[arg(long)]
    pub out: Option<String>,
    /// Print one JSON object: provenance, units, observable, peak_frequency_over_eta and rows
    /// [{frequency_over_eta, power_db}, …] (docs/output.md).
    #[arg(long)]
    pub json: bool,
    #[command(flatten)]
    pub figure: FigureArgs,
    #[command(flatten)]
    pub output: OutputArgs,
}

/// The columns of `spectrum`: (name, unit).
pub const COLUMNS: Columns<'static> = Columns(&[
    ("frequency_over_eta", "angular frequency over eta"),
    (
        "power_db",
        "dB (10 log10 of the mean-square power; a unit sinusoid reads -3 dB)",
    ),
]);

/// `--observable` values: which signal the spectrum is taken of.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum ObservableChoice {
    Beta,
    V,
    Auto,
}

impl ObservableChoice {
    /// The signal for a run whose β samples are `beta` (auto: [`choose_observable`]).
    pub fn resolve(self, beta: &[f64]) -> Observable {
        match self {
            ObservableChoice::Beta => Observable::Beta,
            ObservableChoice::V => Observable::V,
            ObservableChoice::Auto => choose_observable(beta),
        }
    }
}

/// Bytes a spectrum keeps per sample: the samples (τ, β, v), the signal, the window, the complex
/// FFT buffer and its scratch, and half a spectrum row (frequency, power).
pub const SPECTRUM_SAMPLE_BYTES: f64 = SAMPLE_BYTES + 8.0 + 8.0 + 16.0 + 16.0 + 8.0;

/// The spectrum of a preset after its transient, over `periods` section periods, sampled
/// `samples_per_period` times a period (the nearest divisor of the steps per period) by the
/// chosen integrator.
pub fn preset_spectrum(
    p: &Preset,
    integrator: IntegratorArg,
    samples_per_period: usize,
    observable: ObservableChoice,
    progress: &Progress,
) -> Result<(Observable, Spectrum)> {
    let stride = sample_stride(p.run.steps_per_period, samples_per_period);
    let rows = time_history(p, integrator, stride, progress)?;
    let beta: Vec<f64> = rows.iter().map(|r| r[1]).collect();
    let obs = observable.resolve(&beta);
    let signal: Vec<f64> = match obs {
        Observable::V => rows.iter().map(|r| r[2]).collect(),
        Observable::Beta => beta,
    };
    let dt = p.rk4()?.h * stride as f64;
    Ok((obs, power_spectrum(&signal, dt, p.params.eta)))
}

/// Spectrum of a controlled run (the same sampling as the uncontrolled `spectrum`).
pub fn controlled_spectrum(
    p: &Preset,
    samples_per_period: usize,
    observable: ObservableChoice,
    progress: &Progress,
) -> Result<(Observable, Spectrum)> {
    let n = p.run.steps_per_period;
    let stride = sample_stride(n, samples_per_period);
    let mut traj = p.controlled_trajectory()?;
    crate::cli::progress::transient(p.run.transient, progress.quiet(), |n| traj.skip_periods(n))?;
    let count = p.run.periods * (n / stride);
    let (mut beta, mut v) = (Vec::with_capacity(count), Vec::with_capacity(count));
    for i in 0..count {
        traj.advance(stride)?;
        let x = traj.state();
        beta.push(x[0]);
        v.push(x[1]);
        if i % PROGRESS_STRIDE == 0 {
            progress.set_position(i as u64);
        }
    }
    let obs = observable.resolve(&beta);
    let signal = if obs == Observable::V { &v } else { &beta };
    Ok((
        obs,
        power_spectrum(signal, traj.rk.h * stride as f64, p.params.eta),
    ))
}

pub fn run(a: &SpectrumArgs) -> Result<()> {
    a.figure.check()?;
    let [png, svg] = a.figure.outputs();
    check_outputs(&[("--out", a.out.as_deref(), Format::Csv), png, svg])?;
    let p = a.common.preset()?;
    // the bounds first: the stride search runs over the divisors of the steps per period
    let n = p.run.steps_per_period;
    check_history(
        "spectrum",
        &p,
        (
            sample_estimate(&p, n / a.samples_per_period.clamp(1, n.max(1))),
            "samples",
        ),
        SPECTRUM_SAMPLE_BYTES,
        "lower --periods or --samples-per-period",
    )?;
    let prov = provenance::of_run("spectrum", &a.common, &p)?;
    let stride = sample_stride(n, a.samples_per_period);
    let progress = Progress::new(sample_count(&p, stride) as u64, "sampling", a.output.quiet);
    let (obs, sp) = if p.control.is_active() {
        crate::cli::control::require_rk4(&p, a.common.integrator)?;
        controlled_spectrum(&p, a.samples_per_period, a.observable, &progress)?
    } else {
        preset_spectrum(
            &p,
            a.common.integrator,
            a.samples_per_period,
            a.observable,
            &progress,
        )?
    };
    progress.finish();
    if a.figure.any() {
        let signal = match obs {
            Observable::Beta => "β",
            Observable::V => "v",
        };
        let figure = SpectrumFigure {
            title: format!("Power spectrum of {signal}, preset {}", p.name),
            signal: signal.into(),
            freq_over_eta: sp.freq_over_eta.clone(),
            power_db: sp.power_db.clone(),
        };
        a.figure.save(&figure, &prov.json())?;
    }
    if a.json {
        let rows = sp
            .freq_over_eta
            .iter()
            .zip(&sp.power_db)
            .map(|(f, d)| COLUMNS.record([num(*f), num(*d)]))
            .collect();
        let fields = serde_json::json!({
            "observable": obs,
            "peak_frequency_over_eta": sp.peak().map(num),
        });
        return print_json(&COLUMNS.document(prov.json(), fields, rows));
    }
    let mut out = Out::to(a.out.as_deref())?;
    out.provenance(&a.output, &prov.csv_line())?;
    out.csv(
        &COLUMNS.header(),
        sp.freq_over_eta
            .iter()
            .zip(&sp.power_db)
            .map(|(f, d)| format!("{},{}", csv_num(*f), csv_num(*d))),
    )?;
    out.finish()
}
