//! Progress bars: drawn on a terminal, hidden for `--quiet` and `--json`.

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

/// [`oon_bench::run_scan`] with a bar by room (hidden when `hidden`).
pub fn scan_with_bar(
    scene: &oon_sim::Scene,
    nav: &oon_sim::NavGrid,
    cfg: &oon_config::Config,
    options: oon_bench::ScanOptions<'_>,
    hidden: bool,
) -> anyhow::Result<oon_bench::ScannedHouse> {
    let bar = bar(
        0,
        "{bar:30} {pos}/{len} rooms scanned {msg} {elapsed}",
        hidden,
    );
    let scanned = oon_bench::run_scan(
        scene,
        nav,
        cfg,
        options,
        |room, rooms| {
            bar.set_length(rooms as u64);
            bar.set_message(room.to_owned());
            bar.inc(1);
        },
        |_| (),
    )?;
    bar.finish_and_clear();
    Ok(scanned)
}
