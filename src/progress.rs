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
