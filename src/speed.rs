//! Speeds as people write them. A bare number is refused: km/h and m/s differ by 3.6 and both
//! are common, so guessing would silently run the wrong test.

/// A speed that cannot be read, with the text given.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum SpeedError {
    /// The text does not start with a number (the text given).
    #[error("`{0}` is not a speed: expected a number and a unit, e.g. `80 km/h` or `22.2 m/s`")]
    NotANumber(String),
    /// A bare number, refused because km/h and m/s are both common.
    #[error("speed `{text}` has no unit: write `{value} km/h` or `{value} m/s`")]
    NoUnit {
        /// The text given.
        text: String,
        /// The number read from it.
        value: f64,
    },
    /// A unit other than km/h, m/s or mph.
    #[error("unknown speed unit `{unit}` in `{text}`: use km/h, m/s or mph")]
    UnknownUnit {
        /// The unit as written.
        unit: String,
        /// The text given.
        text: String,
    },
    /// A speed outside the range a run accepts.
    #[error("speed `{text}` {rule}")]
    OutOfRange {
        /// The text given.
        text: String,
        /// The range broken, with the value in m/s.
        rule: crate::limits::LimitError,
    },
}

/// Parses `80 km/h`, `80kmh`, `80 kph`, `22.2 m/s`, `22.2mps` or `50 mph` into m/s.
pub fn parse_speed(text: &str) -> Result<f64, SpeedError> {
    let t = text.trim();
    let split = t
        .find(|c: char| {
            !(c.is_ascii_digit() || c == '.' || c == '-' || c == '+' || c == 'e' || c == 'E')
        })
        .unwrap_or(t.len());
    let (number, unit) = t.split_at(split);
    let value: f64 = number
        .trim()
        .parse()
        .map_err(|_| SpeedError::NotANumber(text.to_string()))?;
    let factor = match unit.trim().to_ascii_lowercase().as_str() {
        "" => {
            return Err(SpeedError::NoUnit {
                text: text.to_string(),
                value,
            })
        }
        "km/h" | "kmh" | "kph" | "km/hr" => 1.0 / 3.6,
        "m/s" | "mps" => 1.0,
        // The international mile, 1609.344 m, per hour.
        "mph" | "mi/h" => 1609.344 / 3600.0,
        other => {
            return Err(SpeedError::UnknownUnit {
                unit: other.to_string(),
                text: text.to_string(),
            })
        }
    };
    crate::limits::SPEED
        .check(value * factor)
        .map_err(|rule| SpeedError::OutOfRange {
            text: text.to_string(),
            rule,
        })
}

#[cfg(test)]
mod tests {
    use super::parse_speed;

    #[test]
    fn units() {
        assert!((parse_speed("80 km/h").unwrap() - 80.0 / 3.6).abs() < 1e-12);
        assert!((parse_speed("80kmh").unwrap() - 80.0 / 3.6).abs() < 1e-12);
        assert_eq!(parse_speed("22.2 m/s").unwrap(), 22.2);
        assert!(parse_speed("80")
            .unwrap_err()
            .to_string()
            .contains("no unit"));
        assert!(parse_speed("80 knots")
            .unwrap_err()
            .to_string()
            .contains("unknown speed unit"));
        assert!(parse_speed("-3 m/s").is_err());
    }

    #[test]
    fn mph_is_the_international_mile_per_hour() {
        // 60 mph = 26.8224 m/s exactly (1 mi = 1609.344 m).
        assert!((parse_speed("60 mph").unwrap() - 26.8224).abs() < 1e-12);
        assert!((parse_speed("60mph").unwrap() - 26.8224).abs() < 1e-12);
        assert!((parse_speed("60 mi/h").unwrap() - 26.8224).abs() < 1e-12);
    }
}
