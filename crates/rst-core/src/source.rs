//! Where a field stands in a RON file.
//!
//! serde reports line and column for syntax errors and unknown or missing fields, but a value
//! that parses and then fails validation (a low hardstop above the high one, a non-unit axis)
//! has no position once deserialized. [`locate`] finds it again: it scans the RON text, tracks
//! the path of struct fields and list indices, and returns the 1-based line and column of the
//! field named by a path such as `joints[3].low_deg`.
//!
//! The scanner knows RON's comments (line and nested block), strings, raw strings and chars, so
//! brackets or names inside them never count. Unnamed parentheses (enum variant wrappers such as
//! `ModifiedDh([...])`, tuples such as `(0.0, 0.0, 1.0)`) count as list-like levels: a tuple's
//! elements are addressed by index (`por_offset_m[2]`), and a variant wrapper's single element
//! may be skipped in the path (`geometry[1].a_m` for `geometry: ModifiedDh([..., (a_m: ...)])`).

/// One step of a path: a struct field name or an element index.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Segment {
    /// A named struct field.
    Field(String),
    /// An element of a list, tuple or unnamed wrapper.
    Index(usize),
}

/// A 1-based line and column in a text file.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub struct Position {
    /// Line, from 1.
    pub line: usize,
    /// Column in characters, from 1.
    pub col: usize,
}

impl std::fmt::Display for Position {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}:{}", self.line, self.col)
    }
}

/// Parse a path such as `arms[1].resolver.weights[0]` into segments.
/// Returns `None` for a malformed path.
pub fn parse_path(path: &str) -> Option<Vec<Segment>> {
    let mut out = Vec::new();
    for part in path.split('.') {
        if part.is_empty() {
            return None;
        }
        let (name, mut rest) = match part.find('[') {
            Some(i) => (&part[..i], &part[i..]),
            None => (part, ""),
        };
        if !name.is_empty() {
            out.push(Segment::Field(name.to_string()));
        }
        while let Some(stripped) = rest.strip_prefix('[') {
            let end = stripped.find(']')?;
            out.push(Segment::Index(stripped[..end].parse().ok()?));
            rest = &stripped[end + 1..];
        }
        if !rest.is_empty() {
            return None;
        }
    }
    Some(out)
}

#[derive(Clone, Copy, PartialEq, Eq)]
enum Level {
    /// `(` with named fields so far, or not yet known.
    Paren,
    /// `[` list.
    Bracket,
    /// `{` map.
    Brace,
}

struct Frame {
    level: Level,
    index: usize,
    key: Option<String>,
    keyed: bool,
    /// An unnamed `(` right after a name (`ModifiedDh(`, `Constant(`): a variant or struct
    /// wrapper, transparent in paths while it holds its first element.
    wrapper: bool,
}

/// Recorded path element: a field, or an index that may be skipped when it is a 0 inside an
/// unnamed parenthesis (a variant wrapper).
#[derive(Clone, Debug)]
enum Rec {
    Field(String),
    Index { i: usize, skippable: bool },
}

struct Scanner {
    chars: Vec<char>,
    pos: usize,
    line: usize,
    col: usize,
}

impl Scanner {
    fn new(text: &str) -> Self {
        Self {
            chars: text.chars().collect(),
            pos: 0,
            line: 1,
            col: 1,
        }
    }
    fn peek(&self) -> Option<char> {
        self.chars.get(self.pos).copied()
    }
    fn peek_at(&self, k: usize) -> Option<char> {
        self.chars.get(self.pos + k).copied()
    }
    fn bump(&mut self) -> Option<char> {
        let c = self.chars.get(self.pos).copied()?;
        self.pos += 1;
        if c == '\n' {
            self.line += 1;
            self.col = 1;
        } else {
            self.col += 1;
        }
        Some(c)
    }
    fn here(&self) -> Position {
        Position {
            line: self.line,
            col: self.col,
        }
    }
    /// Skip white space and comments.
    fn skip_trivia(&mut self) {
        loop {
            match (self.peek(), self.peek_at(1)) {
                (Some(c), _) if c.is_whitespace() => {
                    self.bump();
                }
                (Some('/'), Some('/')) => {
                    while let Some(c) = self.bump() {
                        if c == '\n' {
                            break;
                        }
                    }
                }
                (Some('/'), Some('*')) => {
                    self.bump();
                    self.bump();
                    let mut depth = 1;
                    while depth > 0 {
                        match (self.peek(), self.peek_at(1)) {
                            (Some('*'), Some('/')) => {
                                self.bump();
                                self.bump();
                                depth -= 1;
                            }
                            (Some('/'), Some('*')) => {
                                self.bump();
                                self.bump();
                                depth += 1;
                            }
                            (Some(_), _) => {
                                self.bump();
                            }
                            (None, _) => break,
                        }
                    }
                }
                _ => break,
            }
        }
    }
    fn skip_string(&mut self) {
        // at the opening quote
        self.bump();
        while let Some(c) = self.bump() {
            match c {
                '\\' => {
                    self.bump();
                }
                '"' => break,
                _ => {}
            }
        }
    }
    fn skip_raw_string(&mut self) {
        // at 'r'
        self.bump();
        let mut hashes = 0;
        while self.peek() == Some('#') {
            self.bump();
            hashes += 1;
        }
        if self.peek() != Some('"') {
            return;
        }
        self.bump();
        'outer: while let Some(c) = self.bump() {
            if c == '"' {
                for k in 0..hashes {
                    if self.peek_at(k) != Some('#') {
                        continue 'outer;
                    }
                }
                for _ in 0..hashes {
                    self.bump();
                }
                break;
            }
        }
    }
    fn skip_char_literal(&mut self) {
        self.bump();
        while let Some(c) = self.bump() {
            match c {
                '\\' => {
                    self.bump();
                }
                '\'' => break,
                _ => {}
            }
        }
    }
}

fn current_path(stack: &[Frame]) -> Vec<Rec> {
    let mut path = Vec::new();
    for f in stack {
        match f.level {
            Level::Paren if f.keyed => {
                if let Some(k) = &f.key {
                    path.push(Rec::Field(k.clone()));
                }
            }
            Level::Paren if f.wrapper && f.index == 0 => {}
            Level::Paren => path.push(Rec::Index {
                i: f.index,
                skippable: f.index == 0,
            }),
            Level::Bracket => path.push(Rec::Index {
                i: f.index,
                skippable: false,
            }),
            Level::Brace => {
                if let Some(k) = &f.key {
                    path.push(Rec::Field(k.clone()));
                }
            }
        }
    }
    path
}

fn matches(rec: &[Rec], query: &[Segment]) -> bool {
    match (rec.first(), query.first()) {
        (None, None) => true,
        (None, Some(_)) => false,
        (
            Some(Rec::Index {
                skippable: true, ..
            }),
            _,
        ) if matches(&rec[1..], query) => true,
        (Some(r), Some(q)) => {
            let same = match (r, q) {
                (Rec::Field(a), Segment::Field(b)) => a == b,
                (Rec::Index { i, .. }, Segment::Index(j)) => i == j,
                _ => false,
            };
            same && matches(&rec[1..], &query[1..])
        }
        (Some(_), None) => false,
    }
}

/// The 1-based position of the field or element at `path` in the RON `text`: the start of the
/// field name for a field, the start of the value for a list or tuple element.
/// Returns `None` when the path is malformed or not found.
pub fn locate(text: &str, path: &str) -> Option<Position> {
    let query = parse_path(path)?;
    let mut found = None;
    scan(text, |rec, pos| {
        if found.is_none() && matches(rec, &query) {
            found = Some(pos);
        }
    });
    found
}

/// Walk `text`, calling `visit(path, position)` at every field name and every element start.
fn scan(text: &str, mut visit: impl FnMut(&[Rec], Position)) {
    let mut s = Scanner::new(text);
    let mut stack: Vec<Frame> = Vec::new();
    // whether the next token starts a new element of the innermost container
    let mut element_pending = false;
    // whether the last token was a name not followed by `:` (a variant or struct name)
    let mut after_name = false;
    loop {
        s.skip_trivia();
        let Some(c) = s.peek() else { break };
        let start = s.here();
        if element_pending && !matches!(c, ')' | ']' | '}' | ',') {
            element_pending = false;
            if let Some(top) = stack.last() {
                let wrapped = top.wrapper && top.index == 0;
                if !wrapped
                    && (top.level == Level::Bracket || (top.level == Level::Paren && !top.keyed))
                {
                    // peek whether this is `ident :` (then the paren becomes keyed)
                    if !(top.level == Level::Paren && is_key_ahead(&s)) {
                        visit(&current_path(&stack), start);
                    }
                }
            }
        }
        let wrapper = c == '(' && after_name;
        after_name = false;
        match c {
            '(' | '[' | '{' => {
                s.bump();
                stack.push(Frame {
                    level: match c {
                        '(' => Level::Paren,
                        '[' => Level::Bracket,
                        _ => Level::Brace,
                    },
                    index: 0,
                    key: None,
                    keyed: false,
                    wrapper,
                });
                element_pending = true;
            }
            ')' | ']' | '}' => {
                s.bump();
                stack.pop();
            }
            ',' => {
                s.bump();
                if let Some(top) = stack.last_mut() {
                    top.index += 1;
                    top.key = None;
                }
                element_pending = true;
            }
            '"' => s.skip_string(),
            '\'' => s.skip_char_literal(),
            'r' if matches!(s.peek_at(1), Some('#') | Some('"')) => s.skip_raw_string(),
            c if c.is_alphabetic() || c == '_' => {
                let mut ident = String::new();
                while let Some(c) = s.peek() {
                    if c.is_alphanumeric() || c == '_' {
                        ident.push(c);
                        s.bump();
                    } else {
                        break;
                    }
                }
                s.skip_trivia();
                if s.peek() == Some(':') {
                    s.bump();
                    if let Some(top) = stack.last_mut() {
                        if top.level == Level::Paren || top.level == Level::Brace {
                            top.keyed = true;
                            top.key = Some(ident);
                            visit(&current_path(&stack), start);
                        }
                    }
                } else {
                    after_name = true;
                }
            }
            _ => {
                s.bump();
            }
        }
    }
}

/// True when the scanner stands at `identifier` followed by `:` (a struct field key).
fn is_key_ahead(s: &Scanner) -> bool {
    let mut k = 0;
    match s.peek_at(k) {
        Some(c) if c.is_alphabetic() || c == '_' => {}
        _ => return false,
    }
    while let Some(c) = s.peek_at(k) {
        if c.is_alphanumeric() || c == '_' {
            k += 1;
        } else {
            break;
        }
    }
    while let Some(c) = s.peek_at(k) {
        if c.is_whitespace() {
            k += 1;
        } else {
            break;
        }
    }
    s.peek_at(k) == Some(':')
}

#[cfg(test)]
mod tests {
    use super::*;

    const TEXT: &str = r#"// a model
(
    name: "arm (test) [x]",
    /* block (with parens) */
    geometry: ModifiedDh([
        (a_m: 0.0, alpha_deg: 0.0),
        (a_m: 1.0,
         alpha_deg: 90.0),
    ]),
    joints: [
        (name: "j1", low_deg: -10.0),
        (name: "j2", low_deg: 10.0),
    ],
    por_offset_m: (0.0, 0.0, 0.2),
)
"#;

    #[test]
    fn variant_wrappers_are_transparent() {
        // the first DH row, not the `[` of `ModifiedDh([`
        assert_eq!(
            locate(TEXT, "geometry[0]"),
            Some(Position { line: 6, col: 9 })
        );
        let t = "(weights: Constant([1.0, 2.0, 3.0]), pair: Both(1, 2))";
        assert_eq!(locate(t, "weights[2]").map(|p| p.col), Some(31));
        assert_eq!(locate(t, "pair[1]").map(|p| p.col), Some(52));
    }

    #[test]
    fn parses_paths() {
        assert_eq!(
            parse_path("joints[1].low_deg"),
            Some(vec![
                Segment::Field("joints".into()),
                Segment::Index(1),
                Segment::Field("low_deg".into())
            ])
        );
        assert_eq!(parse_path("a..b"), None);
        assert_eq!(parse_path("a[x]"), None);
    }

    #[test]
    fn locates_fields_elements_and_tuple_members() {
        assert_eq!(locate(TEXT, "name"), Some(Position { line: 3, col: 5 }));
        assert_eq!(
            locate(TEXT, "joints[1].low_deg"),
            Some(Position { line: 12, col: 22 })
        );
        assert_eq!(
            locate(TEXT, "geometry[1].alpha_deg"),
            Some(Position { line: 8, col: 10 })
        );
        assert_eq!(
            locate(TEXT, "joints[1]"),
            Some(Position { line: 12, col: 9 })
        );
        assert_eq!(
            locate(TEXT, "por_offset_m[2]"),
            Some(Position { line: 14, col: 30 })
        );
        assert_eq!(locate(TEXT, "joints[7]"), None);
        assert_eq!(locate(TEXT, "missing"), None);
    }
}

/// An error at a place in a source file: what every loader of RON files reports.
///
/// Displayed as `file:line:col: field `path`: message`, the form editors and terminals link.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("{file}:{}: {}{message}", pos.map(|p| p.to_string()).unwrap_or_else(|| "?".into()), field.as_ref().map(|f| format!("field `{f}`: ")).unwrap_or_default())]
pub struct SourceError {
    /// The file (as given by the caller).
    pub file: String,
    /// Where in the file, when known.
    pub pos: Option<Position>,
    /// The field path (`joints[2].low_deg`) or field name, when known.
    pub field: Option<String>,
    /// What is wrong, lowercase.
    pub message: String,
}

impl SourceError {
    /// An error about the field at `path` in `text`, located by [`locate`].
    pub fn at_field(file: &str, text: &str, path: &str, message: impl Into<String>) -> Self {
        Self {
            file: file.to_string(),
            pos: locate(text, path),
            field: Some(path.to_string()),
            message: message.into(),
        }
    }
}

/// The RON options every rst loader uses: `UNWRAP_VARIANT_NEWTYPES` (flat module configs) and
/// `IMPLICIT_SOME` (optional fields written without `Some(...)`).
pub fn ron_options() -> ron::Options {
    ron::Options::default().with_default_extension(
        ron::extensions::Extensions::UNWRAP_VARIANT_NEWTYPES
            | ron::extensions::Extensions::IMPLICIT_SOME,
    )
}

/// Deserialize `text` (the contents of `file`) with [`ron_options`], turning a RON error into a
/// [`SourceError`] with line, column and, where RON names it, the field and the valid choices.
pub fn from_ron_str<T: serde::de::DeserializeOwned>(
    file: &str,
    text: &str,
) -> Result<T, SourceError> {
    ron_options()
        .from_str(text)
        .map_err(|e| ron_error(file, &e))
}

/// Convert a RON error into a [`SourceError`].
pub fn ron_error(file: &str, e: &ron::error::SpannedError) -> SourceError {
    use ron::Error as E;
    let pos = Some(Position {
        line: e.span.start.line,
        col: e.span.start.col,
    });
    let list = |xs: &[&str]| {
        xs.iter()
            .map(|x| format!("`{x}`"))
            .collect::<Vec<_>>()
            .join(", ")
    };
    let (field, message) = match &e.code {
        E::NoSuchStructField {
            expected,
            found,
            outer,
        } => (
            Some(found.clone()),
            format!(
                "unknown field `{found}`{}; expected one of {}",
                outer
                    .as_ref()
                    .map(|o| format!(" in `{o}`"))
                    .unwrap_or_default(),
                list(expected)
            ),
        ),
        E::MissingStructField { field, outer } => (
            Some(field.to_string()),
            format!(
                "missing field `{field}`{}",
                outer
                    .as_ref()
                    .map(|o| format!(" in `{o}`"))
                    .unwrap_or_default()
            ),
        ),
        E::DuplicateStructField { field, outer } => (
            Some(field.to_string()),
            format!(
                "duplicate field `{field}`{}",
                outer
                    .as_ref()
                    .map(|o| format!(" in `{o}`"))
                    .unwrap_or_default()
            ),
        ),
        E::NoSuchEnumVariant {
            expected,
            found,
            outer,
        } => (
            outer.clone(),
            format!(
                "unknown variant `{found}`; expected one of {}",
                list(expected)
            ),
        ),
        other => (None, lowercase_first(&other.to_string())),
    };
    SourceError {
        file: file.to_string(),
        pos,
        field,
        message,
    }
}

fn lowercase_first(s: &str) -> String {
    let mut c = s.chars();
    match c.next() {
        Some(f) => f.to_lowercase().collect::<String>() + c.as_str(),
        None => String::new(),
    }
}
