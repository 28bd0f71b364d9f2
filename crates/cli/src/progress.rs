//! Progress bars: drawn on a terminal, hidden for `--quiet` and `--json`.

use std::sync::{Mutex, PoisonError};

/// A bar of `len` steps drawn with the indicatif `template` (the plain default when the
/// template does not parse), or hidden.
pub fn bar(len: u64, template: &str, hidden: bool) -> indicatif::ProgressBar {
    let bar = indicatif::ProgressBar::new(len);
    if hidden {
        bar.set_draw_target(indicatif::ProgressDrawTarget::hidden());
    }
    bar.set_style(
        indicatif::ProgressStyle::with_template(template)
            .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
    );
    bar
}

/// A job's [`oon_pipeline::Progress`] as bars: a bar per stage of known length, a spinner
/// for the others.
pub struct Bars {
    hidden: bool,
    current: Mutex<Option<indicatif::ProgressBar>>,
}

impl Bars {
    /// Bars, drawn unless `hidden`.
    pub fn new(hidden: bool) -> Self {
        Self {
            hidden,
            current: Mutex::new(None),
        }
    }

    fn with(&self, f: impl FnOnce(&indicatif::ProgressBar)) {
        if let Some(bar) = self
            .current
            .lock()
            .unwrap_or_else(PoisonError::into_inner)
            .as_ref()
        {
            f(bar);
        }
    }
}

impl oon_pipeline::Progress for Bars {
    fn begin(&self, what: &str, len: u64) {
        let new = if what.is_empty() {
            let spin = bar(0, "{spinner} {msg} {elapsed}", self.hidden);
            spin.enable_steady_tick(std::time::Duration::from_millis(120));
            spin
        } else {
            let template = format!("{{bar:30}} {{pos}}/{{len}} {what} {{msg}} {{elapsed}}");
            bar(len, &template, self.hidden)
        };
        let old = self
            .current
            .lock()
            .unwrap_or_else(PoisonError::into_inner)
            .replace(new);
        if let Some(old) = old {
            old.finish_and_clear();
        }
    }

    fn set_len(&self, len: u64) {
        self.with(|b| b.set_length(len));
    }

    fn message(&self, message: &str) {
        self.with(|b| b.set_message(message.to_owned()));
    }

    fn step(&self) {
        self.with(|b| b.inc(1));
    }

    fn set_position(&self, done: u64) {
        self.with(|b| b.set_position(done));
    }

    fn end(&self) {
        let old = self
            .current
            .lock()
            .unwrap_or_else(PoisonError::into_inner)
            .take();
        if let Some(old) = old {
            old.finish_and_clear();
        }
    }
}

/// [`oon_bench::run_scan`] with a bar by room (hidden when `hidden`).
pub fn scan_with_bar(
    scene: &oon_sim::Scene,
    nav: &oon_sim::NavGrid,
    cfg: &oon_config::Config,
    options: oon_bench::ScanOptions<'_>,
    hidden: bool,
) -> anyhow::Result<oon_bench::ScannedHouse> {
    Ok(oon_pipeline::scan_with_progress(
        scene,
        nav,
        cfg,
        options,
        &Bars::new(hidden),
    )?)
}
