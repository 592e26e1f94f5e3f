//! The locator: where a field stands in a RON text ([`locate`]), and how deep its brackets
//! nest ([`check_nesting`]).

use super::SourceError;

/// The deepest nesting of brackets (`(`, `[`, `{`) a RON file may have. rst's own files nest
/// at most 6 deep; RON's parser stops at 128. A deeper file is refused before it is parsed
/// ([`check_nesting`]), and the locator stops there.
pub const MAX_NESTING: usize = 64;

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

/// The query positions reachable after a prefix of the path: bit `p` set means the first `p`
/// segments of the query match the path so far. Queries longer than [`MAX_QUERY`] segments are
/// never found.
type Reach = u128;

/// The longest path [`locate`] looks for, in segments.
const MAX_QUERY: usize = 127;

/// The path element a frame stands for, given its current state: a field, or an element
/// index that a query may skip when it is a 0 inside an unnamed parenthesis (a variant
/// wrapper), or nothing (a wrapper holding its first element, a struct before its first key).
enum Elem<'a> {
    None,
    Field(&'a str),
    Index { i: usize, skippable: bool },
}

fn elem(f: &Frame) -> Elem<'_> {
    match f.level {
        Level::Paren if f.keyed => f.key.as_deref().map_or(Elem::None, Elem::Field),
        Level::Paren if f.wrapper && f.index == 0 => Elem::None,
        Level::Paren => Elem::Index {
            i: f.index,
            skippable: f.index == 0,
        },
        Level::Bracket => Elem::Index {
            i: f.index,
            skippable: false,
        },
        Level::Brace => f.key.as_deref().map_or(Elem::None, Elem::Field),
    }
}

/// The positions reachable after `reach` and one more path element `e`; `work` counts the
/// positions tried.
fn advance(query: &[Segment], reach: Reach, e: &Elem<'_>, work: &mut u64) -> Reach {
    if matches!(e, Elem::None) {
        return reach;
    }
    let mut out = 0;
    let mut bits = reach;
    while bits != 0 {
        let p = bits.trailing_zeros() as usize;
        bits &= bits - 1;
        *work += 1;
        if let Elem::Index {
            skippable: true, ..
        } = e
        {
            out |= 1 << p;
        }
        let same = match (e, query.get(p)) {
            (Elem::Field(a), Some(Segment::Field(b))) => a == b,
            (Elem::Index { i, .. }, Some(Segment::Index(j))) => i == j,
            _ => false,
        };
        if same {
            out |= 1 << (p + 1);
        }
    }
    out
}

/// The 1-based position of the field or element at `path` in the RON `text`: the start of the
/// field name for a field, the start of the value for a list or tuple element.
/// Returns `None` when the path is malformed or not found, and for a text nested deeper than
/// [`MAX_NESTING`] (where the search stops).
pub fn locate(text: &str, path: &str) -> Option<Position> {
    locate_counting(text, path).0
}

/// [`locate`], and the work it did: characters read plus path positions tried. The work grows
/// linearly with the text (at most [`MAX_NESTING`] + 1 positions per field or element), which
/// a test checks at two sizes.
#[doc(hidden)]
pub fn locate_counting(text: &str, path: &str) -> (Option<Position>, u64) {
    let Some(query) = parse_path(path).filter(|q| q.len() <= MAX_QUERY) else {
        return (None, 0);
    };
    let done: Reach = 1 << query.len();
    let mut work = 0;
    let mut found = None;
    scan(text, &query, &mut work, |reach, pos| {
        if reach & done != 0 {
            found = Some(pos);
            true
        } else {
            false
        }
    });
    (found, work)
}

/// Walk `text`, calling `visit(reach, position)` at every field name and every element start,
/// with the query positions `reach` that the path to it reaches; `visit` returns true to stop.
/// Each frame keeps what its parent's path reaches, so a visit costs one path element, not the
/// whole path. The walk stops at a nesting deeper than [`MAX_NESTING`].
fn scan(
    text: &str,
    query: &[Segment],
    work: &mut u64,
    mut visit: impl FnMut(Reach, Position) -> bool,
) {
    let mut s = Scanner::new(text);
    // each frame and what the path reaches before it
    let mut stack: Vec<(Frame, Reach)> = Vec::new();
    let reach_at = |stack: &[(Frame, Reach)], work: &mut u64| match stack.last() {
        None => 1,
        Some((f, before)) => advance(query, *before, &elem(f), work),
    };
    // whether the next token starts a new element of the innermost container
    let mut element_pending = false;
    // whether the last token was a name not followed by `:` (a variant or struct name)
    let mut after_name = false;
    loop {
        let before = s.pos;
        s.skip_trivia();
        let Some(c) = s.peek() else { break };
        let start = s.here();
        if element_pending && !matches!(c, ')' | ']' | '}' | ',') {
            element_pending = false;
            if let Some((top, _)) = stack.last() {
                let wrapped = top.wrapper && top.index == 0;
                if !wrapped
                    && (top.level == Level::Bracket || (top.level == Level::Paren && !top.keyed))
                {
                    // peek whether this is `ident :` (then the paren becomes keyed)
                    if !(top.level == Level::Paren && is_key_ahead(&s))
                        && visit(reach_at(&stack, work), start)
                    {
                        break;
                    }
                }
            }
        }
        let wrapper = c == '(' && after_name;
        after_name = false;
        match c {
            '(' | '[' | '{' => {
                if stack.len() >= MAX_NESTING {
                    break;
                }
                s.bump();
                let reach = reach_at(&stack, work);
                stack.push((
                    Frame {
                        level: match c {
                            '(' => Level::Paren,
                            '[' => Level::Bracket,
                            _ => Level::Brace,
                        },
                        index: 0,
                        key: None,
                        keyed: false,
                        wrapper,
                    },
                    reach,
                ));
                element_pending = true;
            }
            ')' | ']' | '}' => {
                s.bump();
                stack.pop();
            }
            ',' => {
                s.bump();
                if let Some((top, _)) = stack.last_mut() {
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
                    if let Some((top, _)) = stack.last_mut() {
                        if top.level == Level::Paren || top.level == Level::Brace {
                            top.keyed = true;
                            top.key = Some(ident);
                            if visit(reach_at(&stack, work), start) {
                                break;
                            }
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
        *work += (s.pos - before) as u64;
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

/// An error when `text` (the contents of `file`) nests its brackets deeper than
/// [`MAX_NESTING`], at the first bracket past the limit; strings and comments do not count.
/// Linear in the text.
pub fn check_nesting(file: &str, text: &str) -> Result<(), SourceError> {
    let mut s = Scanner::new(text);
    let mut depth = 0usize;
    loop {
        s.skip_trivia();
        let Some(c) = s.peek() else { return Ok(()) };
        match c {
            '(' | '[' | '{' => {
                if depth == MAX_NESTING {
                    return Err(SourceError {
                        file: file.to_string(),
                        pos: Some(s.here()),
                        field: None,
                        message: format!(
                            "brackets nest deeper than {MAX_NESTING} levels, the limit for \
                             rst's RON files"
                        ),
                    });
                }
                depth += 1;
                s.bump();
            }
            ')' | ']' | '}' => {
                depth = depth.saturating_sub(1);
                s.bump();
            }
            '"' => s.skip_string(),
            '\'' => s.skip_char_literal(),
            'r' if matches!(s.peek_at(1), Some('#') | Some('"')) => s.skip_raw_string(),
            _ => {
                s.bump();
            }
        }
    }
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

    /// `blocks` copies of a block nested `depth` deep, each level a keyed struct field, with a
    /// list at the bottom: `(a: (a: ... [1, 2] ...)),`.
    fn nested(blocks: usize, depth: usize) -> String {
        let block = format!("{}[1, 2]{}", "(a: ".repeat(depth), ")".repeat(depth));
        format!("[{}]", vec![block; blocks].join(",\n"))
    }

    #[test]
    fn work_grows_linearly_with_the_text() {
        // deep nesting made the old locator quadratic: it rebuilt the whole path at each field
        for depth in [8, MAX_NESTING - 2] {
            let (small, large) = (nested(200, depth), nested(400, depth));
            let path = "[399].a.b";
            let (found_small, w_small) = locate_counting(&small, path);
            let (found_large, w_large) = locate_counting(&large, path);
            assert_eq!((found_small, found_large), (None, None));
            let ratio = w_large as f64 / w_small as f64;
            assert!(
                (1.9..2.1).contains(&ratio),
                "depth {depth}: {w_small} -> {w_large}"
            );
            // at most a few units of work per character
            assert!(
                w_large < 4 * large.len() as u64,
                "{w_large} for {}",
                large.len()
            );
        }
        // still found, at the right place, at the deepest level allowed
        let t = nested(3, MAX_NESTING - 2);
        let path = format!("[2]{}[1]", ".a".repeat(MAX_NESTING - 2));
        let p = locate(&t, &path).expect("found");
        assert_eq!(p.line, 3);
    }

    #[test]
    fn nesting_past_the_limit_is_refused_where_it_starts() {
        let ok = nested(1, MAX_NESTING - 2);
        assert_eq!(check_nesting("f.ron", &ok), Ok(()));
        let deep = "(".repeat(100_000);
        let e = check_nesting("f.ron", &deep).unwrap_err();
        assert_eq!(
            e.pos,
            Some(Position {
                line: 1,
                col: MAX_NESTING + 1
            })
        );
        assert!(e.to_string().contains("64 levels"), "{e}");
        // brackets in strings and comments do not nest
        let quoted = format!(
            "(a: \"{}\", /* {} */ b: 1)",
            "(".repeat(100),
            "[".repeat(100)
        );
        assert_eq!(check_nesting("f.ron", &quoted), Ok(()));
        // the locator stops at the limit instead of walking 100,000 levels
        let (found, work) = locate_counting(&deep, "a");
        assert_eq!(found, None);
        assert!(work < 4 * MAX_NESTING as u64, "{work}");
    }
}
