//! Named columns of a run's CSV, read by `passim view` and `passim animate`.

/// The time and the requested columns of a run's CSV.
#[derive(Clone, Debug, PartialEq)]
pub struct Columns {
    /// Time of each row (s), non-decreasing.
    pub t: Vec<f64>,
    /// Each row's values of the requested columns, in their order.
    pub rows: Vec<Vec<f64>>,
}

/// Reads the column `t` and the columns `names` of a CSV; errors name the line and the
/// column.
pub fn read_columns(bytes: &[u8], names: &[String]) -> Result<Columns, String> {
    let mut reader = csv::ReaderBuilder::new().has_headers(true).from_reader(bytes);
    let header = reader
        .headers()
        .map_err(|e| format!("cannot read the header: {}", flat(&e)))?
        .clone();
    let column = |name: &str| {
        header
            .iter()
            .position(|h| h == name)
            .ok_or_else(|| format!("the header has no column `{name}`"))
    };
    let t_col = column("t")?;
    let cols = names.iter().map(|n| column(n)).collect::<Result<Vec<_>, _>>()?;
    let mut out = Columns {
        t: Vec::new(),
        rows: Vec::new(),
    };
    for (k, record) in reader.records().enumerate() {
        let line = k + 2;
        let record = record.map_err(|e| format!("line {line}: {}", flat(&e)))?;
        let value = |col: usize| -> Result<f64, String> {
            let text = record.get(col).unwrap_or("");
            text.trim().parse::<f64>().map_err(|_| {
                format!(
                    "line {line}, column `{}`: expected a number, got `{text}`",
                    &header[col]
                )
            })
        };
        let t = value(t_col)?;
        let previous = out.t.last().copied().unwrap_or(f64::NEG_INFINITY);
        if !t.is_finite() || t < previous {
            return Err(format!(
                "line {line}, column `t`: {t} is not a finite time at or after the previous row's {previous}"
            ));
        }
        out.t.push(t);
        out.rows.push(cols.iter().map(|&c| value(c)).collect::<Result<_, _>>()?);
    }
    if out.t.is_empty() {
        return Err("no data rows".into());
    }
    Ok(out)
}

fn flat(e: &csv::Error) -> String {
    e.to_string().replace('\n', " ")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reads_columns_by_name_and_names_bad_cells() {
        let names: Vec<String> = ["y", "x"].map(String::from).to_vec();
        let cols = read_columns(b"t,x,y\n0,1,2\n0.5,3,NaN\n", &names).unwrap();
        assert_eq!(cols.t, vec![0.0, 0.5]);
        assert_eq!(cols.rows[0], vec![2.0, 1.0]);
        assert!(cols.rows[1][0].is_nan());
        assert_eq!(
            read_columns(b"t,x\n0,1\n", &names).unwrap_err(),
            "the header has no column `y`"
        );
        assert_eq!(
            read_columns(b"t,x,y\n0,1,zwei\n", &names).unwrap_err(),
            "line 2, column `y`: expected a number, got `zwei`"
        );
        assert!(read_columns(b"t,x,y\n1,1,1\n0,1,1\n", &names)
            .unwrap_err()
            .starts_with("line 3, column `t`"));
        assert_eq!(read_columns(b"t,x,y\n", &names).unwrap_err(), "no data rows");
    }
}
