//! The FMI `generationDateAndTime` (an `xs:dateTime` in UTC) of a packaging: `SOURCE_DATE_EPOCH`
//! when set (reproducible packaging), else the current time.

use std::time::{SystemTime, UNIX_EPOCH};

/// A calendar date and time in UTC.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct UtcDateTime {
    /// Year (proleptic Gregorian).
    pub year: i64,
    /// Month 1–12.
    pub month: u32,
    /// Day of the month 1–31.
    pub day: u32,
    /// Hour 0–23.
    pub hour: u32,
    /// Minute 0–59.
    pub minute: u32,
    /// Second 0–59.
    pub second: u32,
}

impl UtcDateTime {
    /// The UTC date and time `secs` seconds after 1970-01-01T00:00:00Z.
    pub fn from_unix(secs: i64) -> Self {
        let days = secs.div_euclid(86_400);
        let rem = secs.rem_euclid(86_400);
        // Civil date from a day count (days since 1970-01-01), in 400-year eras of 146 097 days
        // whose years start on 1 March, so the leap day is the last day of a year.
        let z = days + 719_468;
        let era = z.div_euclid(146_097);
        let doe = z.rem_euclid(146_097); // day of era, 0..=146_096
        let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365; // year of era
        let doy = doe - (365 * yoe + yoe / 4 - yoe / 100); // day of the March-based year
        let mp = (5 * doy + 2) / 153; // month from March = 0
        let day = (doy - (153 * mp + 2) / 5 + 1) as u32;
        let month = if mp < 10 { mp + 3 } else { mp - 9 } as u32;
        let year = yoe + era * 400 + i64::from(month <= 2);
        Self {
            year,
            month,
            day,
            hour: (rem / 3600) as u32,
            minute: (rem % 3600 / 60) as u32,
            second: (rem % 60) as u32,
        }
    }

    /// The `xs:dateTime` form, e.g. `2024-05-01T12:00:00Z`.
    pub fn xs_date_time(&self) -> String {
        format!(
            "{:04}-{:02}-{:02}T{:02}:{:02}:{:02}Z",
            self.year, self.month, self.day, self.hour, self.minute, self.second
        )
    }
}

/// The time of this packaging: `SOURCE_DATE_EPOCH` (seconds since 1970, UTC) when set, else now.
pub fn packaging_time() -> Result<UtcDateTime, String> {
    packaging_time_from(std::env::var("SOURCE_DATE_EPOCH").ok().as_deref())
}

/// [`packaging_time`] with the value of `SOURCE_DATE_EPOCH` given (`None`: unset, the time now).
pub fn packaging_time_from(source_date_epoch: Option<&str>) -> Result<UtcDateTime, String> {
    let secs = match source_date_epoch {
        Some(v) => v.trim().parse::<i64>().map_err(|_| {
            format!("SOURCE_DATE_EPOCH = {v:?}: expected whole seconds since 1970-01-01 UTC")
        })?,
        None => SystemTime::now()
            .duration_since(UNIX_EPOCH)
            .map_err(|e| format!("system clock before 1970: {e}"))?
            .as_secs() as i64,
    };
    Ok(UtcDateTime::from_unix(secs))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn known_instants() {
        // Values checked with GNU `date -u -d @SECS`.
        for (secs, text) in [
            (0, "1970-01-01T00:00:00Z"),
            (951_782_400, "2000-02-29T00:00:00Z"),
            (951_868_799, "2000-02-29T23:59:59Z"),
            (951_868_800, "2000-03-01T00:00:00Z"),
            (1_700_000_000, "2023-11-14T22:13:20Z"),
            (4_107_542_400, "2100-03-01T00:00:00Z"),
            (-1, "1969-12-31T23:59:59Z"),
        ] {
            assert_eq!(UtcDateTime::from_unix(secs).xs_date_time(), text, "{secs}");
        }
    }

    #[test]
    fn source_date_epoch_sets_the_time() {
        let t = packaging_time_from(Some("1700000000")).unwrap();
        assert_eq!(t.xs_date_time(), "2023-11-14T22:13:20Z");
        let e = packaging_time_from(Some("yesterday")).unwrap_err();
        assert!(
            e.contains("SOURCE_DATE_EPOCH") && e.contains("seconds"),
            "{e}"
        );
        let now = packaging_time_from(None).unwrap();
        assert!(now.year >= 2024, "{now:?}");
    }

    #[test]
    fn months_have_their_lengths_from_1900_to_2200() {
        let leap = |y: i64| (y % 4 == 0 && y % 100 != 0) || y % 400 == 0;
        let length = |y: i64, m: u32| match m {
            2 if leap(y) => 29,
            2 => 28,
            4 | 6 | 9 | 11 => 30,
            _ => 31,
        };
        let first = -25_567; // 1900-01-01
        let mut prev = UtcDateTime::from_unix(first * 86_400);
        assert_eq!(prev.xs_date_time(), "1900-01-01T00:00:00Z");
        for d in first + 1..first + 300 * 366 {
            let t = UtcDateTime::from_unix(d * 86_400 + 86_399);
            if t.day == 1 {
                assert_eq!(prev.day, length(prev.year, prev.month), "{prev:?}");
                let next = if prev.month == 12 {
                    (prev.year + 1, 1)
                } else {
                    (prev.year, prev.month + 1)
                };
                assert_eq!((t.year, t.month), next);
            } else {
                assert_eq!(
                    (t.year, t.month, t.day),
                    (prev.year, prev.month, prev.day + 1)
                );
            }
            assert_eq!((t.hour, t.minute, t.second), (23, 59, 59));
            prev = t;
        }
    }
}
