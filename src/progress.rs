//! Progress bars over simulated seconds (position in simulated milliseconds).

use indicatif::{ProgressBar, ProgressStyle};

/// A progress bar for `total` simulated seconds, labelled `what`.
pub fn bar(total: f64, what: &str) -> ProgressBar {
    let pb = ProgressBar::new((total * 1000.0).round() as u64);
    pb.set_style(
        ProgressStyle::with_template("{msg} [{elapsed_precise}] {wide_bar} {percent}% (eta {eta})")
            .unwrap_or_else(|_| ProgressStyle::default_bar()),
    );
    pb.set_message(what.to_string());
    pb
}

/// Print `line` above the bar: through the bar while it is drawn (so the two do not garble each
/// other), to standard output when it is hidden (not a terminal, where the bar's own `println`
/// prints nothing).
pub fn say(pb: &ProgressBar, line: impl AsRef<str>) {
    if pb.is_hidden() {
        println!("{}", line.as_ref());
    } else {
        pb.println(line.as_ref());
    }
}
