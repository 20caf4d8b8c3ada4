//! Wall-clock timestamps: milliseconds since the Unix epoch, shown as UTC
//! `YYYY-MM-DD HH:MM:SS`. A leaf module (sessions, runs, batch jobs and the
//! front ends stamp records with it).

use std::time::{SystemTime, UNIX_EPOCH};

/// Now, in milliseconds since the Unix epoch.
pub fn now_ms() -> u64 {
    SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .map(|d| d.as_millis() as u64)
        .unwrap_or(0)
}

/// `ms` as UTC `YYYY-MM-DD HH:MM:SS`.
pub fn format_utc(ms: u64) -> String {
    let format = ::time::format_description::parse_borrowed::<2>(
        "[year]-[month]-[day] [hour]:[minute]:[second]",
    )
    .expect("a valid format description");
    i64::try_from(ms / 1000)
        .ok()
        .and_then(|s| ::time::OffsetDateTime::from_unix_timestamp(s).ok())
        .and_then(|t| t.format(&format).ok())
        .unwrap_or_else(|| format!("{ms} ms after 1970"))
}

/// `ms` as a name part, `YYYYMMDD-HHMMSS` (UTC).
pub fn compact_utc(ms: u64) -> String {
    format_utc(ms).replace(['-', ':'], "").replace(' ', "-")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn formats_known_instants() {
        assert_eq!(format_utc(0), "1970-01-01 00:00:00");
        // 2024-02-29 12:34:56 UTC
        assert_eq!(format_utc(1_709_210_096_000), "2024-02-29 12:34:56");
        assert_eq!(compact_utc(1_709_210_096_000), "20240229-123456");
    }
}
