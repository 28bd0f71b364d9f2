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
