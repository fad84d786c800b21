//! The recorded signals of a run: named columns sampled at the output interval,
//! stored row-major. The simulation owns one table and appends to it.

/// A table of signals; column 0 is `t`.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Signals {
    columns: Vec<String>,
    values: Vec<f64>,
}

/// The per-actuator column suffixes of the foundation issue, in order.
pub const ACTUATOR_COLUMNS: [&str; 9] = ["u_cmd", "u", "p_a", "p_b", "q_a", "q_b", "x", "v", "f"];

impl Signals {
    /// An empty table with these columns.
    pub fn new(columns: Vec<String>) -> Self {
        Self {
            columns,
            values: Vec::new(),
        }
    }

    /// Reserves room for `rows` more rows.
    pub fn reserve_rows(&mut self, rows: usize) {
        self.values.reserve(rows * self.columns.len());
    }

    /// Column names.
    pub fn columns(&self) -> &[String] {
        &self.columns
    }

    /// Appends one row; it must have one value per column.
    pub fn push_row(&mut self, row: &[f64]) {
        debug_assert_eq!(row.len(), self.columns.len());
        self.values.extend_from_slice(row);
    }

    /// Number of rows.
    pub fn len(&self) -> usize {
        self.values
            .len()
            .checked_div(self.columns.len())
            .unwrap_or(0)
    }

    /// True when no row has been recorded.
    pub fn is_empty(&self) -> bool {
        self.values.is_empty()
    }

    /// Row `i`.
    pub fn row(&self, i: usize) -> &[f64] {
        let n = self.columns.len();
        &self.values[i * n..(i + 1) * n]
    }

    /// Index of a named column.
    pub fn column_index(&self, name: &str) -> Option<usize> {
        self.columns.iter().position(|c| c == name)
    }

    /// All values of a named column.
    pub fn column(&self, name: &str) -> Option<Vec<f64>> {
        let j = self.column_index(name)?;
        Some((0..self.len()).map(|i| self.row(i)[j]).collect())
    }

    /// The CSV text: a header line, then one line per row. Numbers use Rust's
    /// shortest round-trip formatting, so equal bits give equal text.
    pub fn to_csv(&self) -> String {
        let mut out = String::with_capacity(self.values.len() * 12 + 256);
        out.push_str(&self.columns.join(","));
        out.push('\n');
        for i in 0..self.len() {
            for (j, v) in self.row(i).iter().enumerate() {
                if j > 0 {
                    out.push(',');
                }
                out.push_str(&format!("{v}"));
            }
            out.push('\n');
        }
        out
    }
}
