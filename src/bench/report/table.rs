//! A results table as data, printed as CSV (for scripts: every float at full precision) or as a
//! GitHub Markdown table (for people: each float with its display digits).

use std::fmt::Write as _;

/// One value of a [`Table`].
#[derive(Debug, Clone, PartialEq)]
pub enum Cell {
    Text(String),
    Int(i64),
    /// `digits` is the number of decimals in Markdown; CSV always writes the value in full.
    Float {
        value: f64,
        digits: usize,
    },
    /// A value that was not measured (an unsupported setting): empty in CSV, `n/a` in Markdown.
    Missing,
}

impl Cell {
    fn is_number(&self) -> bool {
        matches!(self, Cell::Int(_) | Cell::Float { .. })
    }

    /// The CSV field, quoted per RFC 4180 where needed.
    fn csv(&self) -> String {
        match self {
            Cell::Text(text) => csv_field(text),
            Cell::Int(value) => value.to_string(),
            // `{}` is the shortest text that parses back to the same f64.
            Cell::Float { value, .. } => value.to_string(),
            Cell::Missing => String::new(),
        }
    }

    /// The Markdown cell text, escaped so that it stays inside its cell.
    fn markdown(&self) -> String {
        match self {
            Cell::Text(text) => markdown_text(text),
            Cell::Int(value) => value.to_string(),
            Cell::Float { value, digits } => format!("{value:.digits$}"),
            Cell::Missing => "n/a".to_owned(),
        }
    }
}

/// Named columns and rows of cells, every row as long as the columns.
#[derive(Debug, Clone, PartialEq)]
pub struct Table {
    pub columns: Vec<String>,
    pub rows: Vec<Vec<Cell>>,
}

impl Table {
    /// An empty table with these column names.
    pub fn new(columns: &[&str]) -> Table {
        Table {
            columns: columns.iter().map(|&c| c.to_owned()).collect(),
            rows: Vec::new(),
        }
    }

    /// Appends a row.
    ///
    /// # Panics
    /// If the row does not have one cell per column: the caller built it wrong, and a shifted
    /// column in a results file would be worse than a crash.
    pub fn push(&mut self, row: Vec<Cell>) {
        assert_eq!(
            row.len(),
            self.columns.len(),
            "a row of {} cells for the {} columns {:?}",
            row.len(),
            self.columns.len(),
            self.columns
        );
        self.rows.push(row);
    }

    /// The index of the column named `name`.
    pub fn column(&self, name: &str) -> Option<usize> {
        self.columns.iter().position(|c| c == name)
    }

    /// The table as CSV (RFC 4180: comma separated, CRLF line ends are optional and not used;
    /// fields with a comma, quote or line break are quoted, quotes doubled), with a header line.
    pub fn to_csv(&self) -> String {
        let mut csv = String::new();
        let header: Vec<String> = self.columns.iter().map(|c| csv_field(c)).collect();
        csv.push_str(&header.join(","));
        csv.push('\n');
        for row in &self.rows {
            let fields: Vec<String> = row.iter().map(Cell::csv).collect();
            csv.push_str(&fields.join(","));
            csv.push('\n');
        }
        csv
    }

    /// The table as a GitHub Markdown table. A column whose values are all numbers (or missing)
    /// is right-aligned (`---:`) so that digits line up; cells are padded so that the source
    /// reads as a table too.
    pub fn to_markdown(&self) -> String {
        let header: Vec<String> = self.columns.iter().map(|c| markdown_text(c)).collect();
        let body: Vec<Vec<String>> = self
            .rows
            .iter()
            .map(|row| row.iter().map(Cell::markdown).collect())
            .collect();
        let numeric: Vec<bool> = (0..self.columns.len())
            .map(|i| {
                let mut cells = self.rows.iter().map(|row| &row[i]);
                let any_number = cells.clone().any(Cell::is_number);
                any_number && cells.all(|c| c.is_number() || *c == Cell::Missing)
            })
            .collect();
        let widths: Vec<usize> = (0..self.columns.len())
            .map(|i| {
                let longest = body.iter().map(|row| row[i].chars().count());
                // At least 3 so that the alignment row `---` / `--:` is valid.
                longest.fold(header[i].chars().count().max(3), usize::max)
            })
            .collect();

        let mut markdown = String::new();
        push_markdown_row(&mut markdown, &header, &widths, &numeric);
        let alignment: Vec<String> = widths
            .iter()
            .zip(&numeric)
            .map(|(&width, &right)| {
                if right {
                    format!("{}:", "-".repeat(width - 1))
                } else {
                    "-".repeat(width)
                }
            })
            .collect();
        push_markdown_row(&mut markdown, &alignment, &widths, &numeric);
        for row in &body {
            push_markdown_row(&mut markdown, row, &widths, &numeric);
        }
        markdown
    }
}

fn push_markdown_row(out: &mut String, cells: &[String], widths: &[usize], right: &[bool]) {
    out.push('|');
    for ((cell, &width), &right) in cells.iter().zip(widths).zip(right) {
        // Writing to a String cannot fail.
        let _ = if right {
            write!(out, " {cell:>width$} |")
        } else {
            write!(out, " {cell:<width$} |")
        };
    }
    out.push('\n');
}

/// A CSV field, quoted when it holds a comma, a quote or a line break (RFC 4180, section 2).
fn csv_field(text: &str) -> String {
    if text.contains([',', '"', '\n', '\r']) {
        format!("\"{}\"", text.replace('"', "\"\""))
    } else {
        text.to_owned()
    }
}

/// Markdown cell text: a `|` would end the cell and a line break the row.
fn markdown_text(text: &str) -> String {
    text.replace('|', "\\|")
        .replace("\r\n", "<br>")
        .replace('\n', "<br>")
}

#[cfg(test)]
mod tests {
    use super::*;

    fn example() -> Table {
        let mut table = Table::new(&["setting", "frames", "median ms"]);
        table.push(vec![
            Cell::Text("msaa 4".into()),
            Cell::Int(120),
            Cell::Float {
                value: 1.0 / 3.0,
                digits: 2,
            },
        ]);
        table.push(vec![
            Cell::Text("say \"hi\", then\nleave".into()),
            Cell::Int(-5),
            Cell::Missing,
        ]);
        table
    }

    #[test]
    fn csv_quotes_commas_quotes_and_line_breaks() {
        let csv = example().to_csv();
        assert_eq!(
            csv,
            "setting,frames,median ms\n\
             msaa 4,120,0.3333333333333333\n\
             \"say \"\"hi\"\", then\nleave\",-5,\n"
        );
    }

    #[test]
    fn csv_floats_round_trip_exactly() {
        for value in [1.0 / 3.0, 0.1 + 0.2, 1e-300, 123456789.0123, -0.0, 5e300] {
            let mut table = Table::new(&["x"]);
            table.push(vec![Cell::Float { value, digits: 1 }]);
            let csv = table.to_csv();
            let field = csv.lines().nth(1).unwrap();
            assert_eq!(field.parse::<f64>().unwrap().to_bits(), value.to_bits());
        }
    }

    #[test]
    fn markdown_right_aligns_numbers_and_uses_display_digits() {
        let markdown = example().to_markdown();
        let lines: Vec<&str> = markdown.lines().collect();
        assert_eq!(lines.len(), 4);
        assert_eq!(lines[1], "| ----------------------- | -----: | --------: |");
        assert_eq!(lines[2], "| msaa 4                  |    120 |      0.33 |");
        assert_eq!(
            lines[3],
            "| say \"hi\", then<br>leave |     -5 |       n/a |"
        );
    }

    #[test]
    fn markdown_escapes_pipes_in_text() {
        let mut table = Table::new(&["a|b"]);
        table.push(vec![Cell::Text("x|y".into())]);
        let markdown = table.to_markdown();
        assert!(markdown.starts_with("| a\\|b |\n| ---- |\n| x\\|y |"));
    }

    #[test]
    fn columns_are_found_by_name() {
        let table = example();
        assert_eq!(table.column("frames"), Some(1));
        assert_eq!(table.column("fps"), None);
    }

    #[test]
    #[should_panic(expected = "a row of 1 cells for the 3 columns")]
    fn a_row_of_the_wrong_length_is_a_programming_error() {
        example().push(vec![Cell::Missing]);
    }
}
