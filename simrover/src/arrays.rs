//! Serde readers of the fixed-size arrays of the configuration that refuse a wrong length.
//! TOML's deserializer fills `[f64; 2]` from `[0.1, 0.2, 0.3]` by dropping the last value (it
//! never checks that a sequence ended), so a range or a colour with a value too many would be
//! accepted as something else than what was written.

use serde::de::Error as _;
use serde::{Deserialize, Deserializer};

/// `[f64; N]` from exactly `N` numbers.
pub(crate) fn exact<'de, D: Deserializer<'de>, const N: usize>(d: D) -> Result<[f64; N], D::Error> {
    let values = Vec::<f64>::deserialize(d)?;
    let found = values.len();
    values
        .try_into()
        .map_err(|_| D::Error::invalid_length(found, &format!("{N} numbers").as_str()))
}

/// `[[f64; C]; R]` from exactly `R` rows of exactly `C` numbers.
pub(crate) fn exact_rows<'de, D: Deserializer<'de>, const R: usize, const C: usize>(
    d: D,
) -> Result<[[f64; C]; R], D::Error> {
    let rows = Vec::<Vec<f64>>::deserialize(d)?;
    let found = rows.len();
    let mut out = [[0.0; C]; R];
    if found != R {
        return Err(D::Error::invalid_length(
            found,
            &format!("{R} rows of {C} numbers").as_str(),
        ));
    }
    for (slot, row) in out.iter_mut().zip(rows) {
        let n = row.len();
        *slot = row
            .try_into()
            .map_err(|_| D::Error::invalid_length(n, &format!("rows of {C} numbers").as_str()))?;
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use serde::Deserialize;

    #[derive(Debug, Deserialize)]
    struct Ranges {
        #[serde(deserialize_with = "super::exact")]
        range: [f64; 2],
        #[serde(deserialize_with = "super::exact_rows")]
        levels: [[f64; 2]; 3],
    }

    #[test]
    fn arrays_of_the_wrong_length_are_refused_and_right_ones_read() {
        let ok: Ranges =
            toml::from_str("range = [0.1, 0.2]\nlevels = [[0, 1], [1, 2], [2, 3]]").unwrap();
        assert_eq!(ok.range, [0.1, 0.2]);
        assert_eq!(ok.levels[2], [2.0, 3.0]);
        for bad in [
            "range = [0.1, 0.2, 0.3]\nlevels = [[0, 1], [1, 2], [2, 3]]",
            "range = [0.1]\nlevels = [[0, 1], [1, 2], [2, 3]]",
            "range = [0.1, 0.2]\nlevels = [[0, 1], [1, 2], [2, 3, 4]]",
            "range = [0.1, 0.2]\nlevels = [[0, 1], [1, 2], [2, 3], [3, 4]]",
        ] {
            let err = toml::from_str::<Ranges>(bad).unwrap_err().to_string();
            assert!(err.contains("invalid length"), "{bad}: {err}");
        }
    }
}
