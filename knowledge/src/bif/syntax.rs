//! The BIF grammar: text to an unvalidated document, keeping the line of every declaration.
//!
//! Accepts the dialects written by the bnlearn repository, pgmpy and aGrUM/pyAgrum: numbers
//! separated by commas or whitespace, `table`, `default` and row entries, `property` lines,
//! quoted or bare network names, and `//` and `/* */` comments. A UTF-8 byte-order mark at the
//! start (as some Windows editors write) is skipped; invisible characters elsewhere are shown
//! escaped in errors.

use crate::error::{BifError, BifErrorKind, SourceSpot};

/// A `network` block.
#[derive(Debug, Clone, PartialEq, Default)]
pub(crate) struct NetworkDecl {
    pub name: String,
    pub properties: Vec<String>,
}

/// A `variable` block.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct VariableDecl {
    pub name: String,
    pub line: usize,
    /// `(n of discrete[n], state names, line)`, if the block declares a type.
    pub states: Option<(usize, Vec<String>, usize)>,
    pub properties: Vec<String>,
}

/// One entry of a `probability` block.
#[derive(Debug, Clone, PartialEq)]
pub(crate) enum Entry {
    Table {
        values: Vec<f64>,
        line: usize,
    },
    Default {
        values: Vec<f64>,
        line: usize,
    },
    Row {
        states: Vec<String>,
        values: Vec<f64>,
        line: usize,
    },
}

/// A `probability` block.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct ProbabilityDecl {
    pub child: String,
    pub parents: Vec<String>,
    pub line: usize,
    pub entries: Vec<Entry>,
    pub properties: Vec<String>,
}

impl ProbabilityDecl {
    /// Refuses a second `table` or `default` line (`entry`) at `line`: two would contradict
    /// each other or repeat, and neither is what the author meant to happen silently.
    fn check_single(&self, entry: &'static str, line: usize, source: &str) -> Result<(), BifError> {
        let first = self.entries.iter().find_map(|e| match (e, entry) {
            (Entry::Table { line, .. }, "table") | (Entry::Default { line, .. }, "default") => {
                Some(*line)
            }
            _ => None,
        });
        match first {
            Some(first_line) => Err(BifError {
                spot: spot(source, line, Some(&self.child)),
                kind: BifErrorKind::DuplicateEntry { entry, first_line },
            }),
            None => Ok(()),
        }
    }
}

/// A whole BIF file before validation.
#[derive(Debug, Clone, PartialEq, Default)]
pub(crate) struct Document {
    pub network: NetworkDecl,
    pub variables: Vec<VariableDecl>,
    pub probabilities: Vec<ProbabilityDecl>,
}

#[derive(Debug, Clone, PartialEq)]
enum Tok {
    /// Identifiers, keywords and numbers: any run of characters that are not punctuation.
    Word(String),
    /// A double-quoted string, without the quotes.
    Quoted(String),
    /// The raw text of a `property` line, up to (not including) its `;`.
    Property(String),
    Punct(char),
}

/// Control characters other than white space, and the invisible formatting ones (byte-order
/// mark, zero-width spaces and joiners, direction marks), which a name must not hold: two names
/// that print alike must be the same name.
fn is_invisible(c: char) -> bool {
    (c.is_control() && !c.is_whitespace())
        || matches!(c, '\u{200B}'..='\u{200F}' | '\u{2060}'..='\u{2064}' | '\u{FEFF}')
}

/// `text` with its invisible characters escaped, so that an error shows what the file holds.
fn visible(text: &str) -> String {
    text.chars()
        .map(|c| {
            if is_invisible(c) {
                c.escape_unicode().to_string()
            } else {
                c.to_string()
            }
        })
        .collect()
}

/// Refuses a word or quoted string that holds an invisible character.
fn check_visible(text: &str, line: usize, source: &str) -> Result<(), BifError> {
    if text.chars().any(is_invisible) {
        return Err(BifError {
            spot: spot(source, line, None),
            kind: BifErrorKind::InvisibleCharacter(visible(text)),
        });
    }
    Ok(())
}

impl Tok {
    fn describe(&self) -> String {
        match self {
            Tok::Word(w) => format!("`{}`", visible(w)),
            Tok::Quoted(q) => format!("\"{}\"", visible(q)),
            Tok::Property(_) => "a property line".to_string(),
            Tok::Punct(c) => format!("`{c}`"),
        }
    }
}

const PUNCT: &[char] = &['{', '}', '(', ')', '[', ']', ',', ';', '|'];

fn spot(source: &str, line: usize, node: Option<&str>) -> SourceSpot {
    SourceSpot {
        source: source.to_string(),
        line,
        node: node.map(str::to_string),
    }
}

fn lex(text: &str, source: &str) -> Result<Vec<(Tok, usize)>, BifError> {
    let chars: Vec<char> = text.chars().collect();
    let mut toks = Vec::new();
    let mut i = 0;
    let mut line = 1;
    let err = |kind, line| BifError {
        spot: spot(source, line, None),
        kind,
    };
    while i < chars.len() {
        let c = chars[i];
        if c == '\n' {
            line += 1;
            i += 1;
        } else if c.is_whitespace() {
            i += 1;
        } else if c == '/' && chars.get(i + 1) == Some(&'/') {
            while i < chars.len() && chars[i] != '\n' {
                i += 1;
            }
        } else if c == '/' && chars.get(i + 1) == Some(&'*') {
            let start_line = line;
            i += 2;
            loop {
                match chars.get(i) {
                    None => return Err(err(BifErrorKind::UnterminatedComment, start_line)),
                    Some('*') if chars.get(i + 1) == Some(&'/') => {
                        i += 2;
                        break;
                    }
                    Some('\n') => line += 1,
                    Some(_) => {}
                }
                i += 1;
            }
        } else if c == '"' {
            let start_line = line;
            let mut s = String::new();
            i += 1;
            loop {
                match chars.get(i) {
                    None => return Err(err(BifErrorKind::UnterminatedString, start_line)),
                    Some('"') => break,
                    Some(&ch) => {
                        if ch == '\n' {
                            line += 1;
                        }
                        s.push(ch);
                    }
                }
                i += 1;
            }
            i += 1;
            check_visible(&s, start_line, source)?;
            toks.push((Tok::Quoted(s), start_line));
        } else if PUNCT.contains(&c) {
            toks.push((Tok::Punct(c), line));
            i += 1;
        } else {
            let start = i;
            while i < chars.len()
                && !chars[i].is_whitespace()
                && !PUNCT.contains(&chars[i])
                && chars[i] != '"'
                && !(chars[i] == '/' && matches!(chars.get(i + 1), Some('/') | Some('*')))
            {
                i += 1;
            }
            let word: String = chars[start..i].iter().collect();
            if word == "property" {
                // The property text is free-form up to the `;`; keep it verbatim.
                let start_line = line;
                let body_start = i;
                while i < chars.len() && chars[i] != ';' {
                    if chars[i] == '\n' {
                        line += 1;
                    }
                    i += 1;
                }
                let body: String = chars[body_start..i].iter().collect();
                toks.push((Tok::Property(body.trim().to_string()), start_line));
            } else {
                check_visible(&word, line, source)?;
                toks.push((Tok::Word(word), line));
            }
        }
    }
    Ok(toks)
}

struct Parser<'a> {
    toks: Vec<(Tok, usize)>,
    pos: usize,
    source: &'a str,
    /// Line of the last token, for errors at the end of the text.
    last_line: usize,
}

impl<'a> Parser<'a> {
    fn peek(&self) -> Option<&Tok> {
        self.toks.get(self.pos).map(|(t, _)| t)
    }

    fn line(&self) -> usize {
        self.toks
            .get(self.pos)
            .map(|(_, l)| *l)
            .unwrap_or(self.last_line)
    }

    fn syntax(&self, expected: &str, node: Option<&str>) -> BifError {
        let found = self
            .peek()
            .map(Tok::describe)
            .unwrap_or_else(|| "the end of the file".to_string());
        BifError {
            spot: spot(self.source, self.line(), node),
            kind: BifErrorKind::Syntax {
                expected: expected.to_string(),
                found,
            },
        }
    }

    fn punct(&mut self, c: char, node: Option<&str>) -> Result<(), BifError> {
        if self.peek() == Some(&Tok::Punct(c)) {
            self.pos += 1;
            Ok(())
        } else {
            Err(self.syntax(&format!("`{c}`"), node))
        }
    }

    fn eat_punct(&mut self, c: char) -> bool {
        if self.peek() == Some(&Tok::Punct(c)) {
            self.pos += 1;
            true
        } else {
            false
        }
    }

    fn word(&mut self, what: &str, node: Option<&str>) -> Result<String, BifError> {
        match self.peek() {
            Some(Tok::Word(w)) => {
                let w = w.clone();
                self.pos += 1;
                Ok(w)
            }
            _ => Err(self.syntax(what, node)),
        }
    }

    fn document(&mut self) -> Result<Document, BifError> {
        let mut doc = Document::default();
        while let Some(tok) = self.peek().cloned() {
            match tok {
                Tok::Word(w) if w == "network" => {
                    self.pos += 1;
                    doc.network = self.network()?;
                }
                Tok::Word(w) if w == "variable" => {
                    self.pos += 1;
                    doc.variables.push(self.variable()?);
                }
                Tok::Word(w) if w == "probability" => {
                    self.pos += 1;
                    doc.probabilities.push(self.probability()?);
                }
                _ => return Err(self.syntax("`network`, `variable` or `probability`", None)),
            }
        }
        Ok(doc)
    }

    fn network(&mut self) -> Result<NetworkDecl, BifError> {
        let name = match self.peek() {
            Some(Tok::Word(w)) | Some(Tok::Quoted(w)) => w.clone(),
            _ => return Err(self.syntax("a network name", None)),
        };
        self.pos += 1;
        let mut properties = Vec::new();
        self.punct('{', None)?;
        loop {
            match self.peek() {
                Some(Tok::Property(p)) => {
                    properties.push(p.clone());
                    self.pos += 1;
                    self.punct(';', None)?;
                }
                Some(Tok::Punct('}')) => {
                    self.pos += 1;
                    break;
                }
                _ => return Err(self.syntax("`property` or `}`", None)),
            }
        }
        Ok(NetworkDecl { name, properties })
    }

    fn variable(&mut self) -> Result<VariableDecl, BifError> {
        let line = self.line();
        let name = self.word("a variable name", None)?;
        let node = Some(name.as_str());
        let mut decl = VariableDecl {
            name: name.clone(),
            line,
            states: None,
            properties: Vec::new(),
        };
        self.punct('{', node)?;
        loop {
            match self.peek().cloned() {
                Some(Tok::Property(p)) => {
                    decl.properties.push(p);
                    self.pos += 1;
                    self.punct(';', node)?;
                }
                Some(Tok::Word(w)) if w == "type" => {
                    let type_line = self.line();
                    if let Some((_, _, first_line)) = decl.states {
                        return Err(BifError {
                            spot: spot(self.source, type_line, node),
                            kind: BifErrorKind::DuplicateType { first_line },
                        });
                    }
                    self.pos += 1;
                    let ty = self.word("a variable type", node)?;
                    if ty != "discrete" {
                        return Err(BifError {
                            spot: spot(self.source, type_line, node),
                            kind: BifErrorKind::UnsupportedType(ty),
                        });
                    }
                    self.punct('[', node)?;
                    let n_text = self.word("the number of states", node)?;
                    let declared: usize = n_text.parse().map_err(|_| BifError {
                        spot: spot(self.source, type_line, node),
                        kind: BifErrorKind::Syntax {
                            expected: "a whole number of states".to_string(),
                            found: format!("`{n_text}`"),
                        },
                    })?;
                    self.punct(']', node)?;
                    self.punct('{', node)?;
                    let mut states = Vec::new();
                    loop {
                        if self.eat_punct('}') {
                            break;
                        }
                        if !states.is_empty() {
                            self.eat_punct(',');
                        }
                        states.push(self.word("a state name", node)?);
                    }
                    self.eat_punct(';');
                    decl.states = Some((declared, states, type_line));
                }
                Some(Tok::Punct('}')) => {
                    self.pos += 1;
                    break;
                }
                _ => return Err(self.syntax("`type`, `property` or `}`", node)),
            }
        }
        Ok(decl)
    }

    fn probability(&mut self) -> Result<ProbabilityDecl, BifError> {
        let line = self.line();
        self.punct('(', None)?;
        let child = self.word("a variable name", None)?;
        let node = Some(child.as_str());
        let mut parents = Vec::new();
        // `( X | A, B )` as written today, or the older `( X A B )`.
        self.eat_punct('|');
        loop {
            if self.eat_punct(')') {
                break;
            }
            if !parents.is_empty() {
                self.eat_punct(',');
            }
            parents.push(self.word("a parent name or `)`", node)?);
        }
        let mut decl = ProbabilityDecl {
            child: child.clone(),
            parents,
            line,
            entries: Vec::new(),
            properties: Vec::new(),
        };
        self.punct('{', node)?;
        loop {
            let entry_line = self.line();
            match self.peek().cloned() {
                Some(Tok::Property(p)) => {
                    decl.properties.push(p);
                    self.pos += 1;
                    self.punct(';', node)?;
                }
                Some(Tok::Word(w)) if w == "table" => {
                    decl.check_single("table", entry_line, self.source)?;
                    self.pos += 1;
                    let values = self.numbers(node)?;
                    decl.entries.push(Entry::Table {
                        values,
                        line: entry_line,
                    });
                }
                Some(Tok::Word(w)) if w == "default" => {
                    decl.check_single("default", entry_line, self.source)?;
                    self.pos += 1;
                    let values = self.numbers(node)?;
                    decl.entries.push(Entry::Default {
                        values,
                        line: entry_line,
                    });
                }
                Some(Tok::Punct('(')) => {
                    self.pos += 1;
                    let mut states = Vec::new();
                    loop {
                        if self.eat_punct(')') {
                            break;
                        }
                        if !states.is_empty() {
                            self.eat_punct(',');
                        }
                        states.push(self.word("a parent state or `)`", node)?);
                    }
                    let values = self.numbers(node)?;
                    decl.entries.push(Entry::Row {
                        states,
                        values,
                        line: entry_line,
                    });
                }
                Some(Tok::Punct('}')) => {
                    self.pos += 1;
                    break;
                }
                _ => return Err(self.syntax("`table`, `default`, a row `( ... )` or `}`", node)),
            }
        }
        Ok(decl)
    }

    /// Numbers separated by commas or whitespace, up to and including the `;`.
    fn numbers(&mut self, node: Option<&str>) -> Result<Vec<f64>, BifError> {
        let mut values = Vec::new();
        loop {
            if self.eat_punct(';') {
                return Ok(values);
            }
            if !values.is_empty() {
                self.eat_punct(',');
            }
            match self.peek() {
                Some(Tok::Word(w)) => match w.parse::<f64>() {
                    Ok(v) => {
                        values.push(v);
                        self.pos += 1;
                    }
                    Err(_) => return Err(self.syntax("a probability", node)),
                },
                _ => return Err(self.syntax("a probability or `;`", node)),
            }
        }
    }
}

/// Parses BIF text into an unvalidated document. `source` names the text in errors.
pub(crate) fn parse_document(text: &str, source: &str) -> Result<Document, BifError> {
    let text = text.strip_prefix('\u{FEFF}').unwrap_or(text);
    let toks = lex(text, source)?;
    let last_line = toks.last().map(|(_, l)| *l).unwrap_or(1);
    let mut parser = Parser {
        toks,
        pos: 0,
        source,
        last_line,
    };
    parser.document()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reads_comma_and_space_separated_numbers_and_comments() {
        let text = "network \"n\" { property a = b ; }\n/* block\ncomment */\nvariable A { type discrete[2] {x, y}; // trailing\n}\nprobability (A) { default 0.25 0.75; }\n";
        let doc = parse_document(text, "t.bif").unwrap();
        assert_eq!(doc.network.name, "n");
        assert_eq!(doc.network.properties, vec!["a = b".to_string()]);
        assert_eq!(doc.variables[0].line, 4);
        assert_eq!(
            doc.probabilities[0].entries,
            vec![Entry::Default {
                values: vec![0.25, 0.75],
                line: 6
            }]
        );
    }

    #[test]
    fn syntax_error_names_line_and_token() {
        let err = parse_document(
            "variable A {\n type discrete[2] { x, y };\n}\nprobability (A) {\n table 0.5, zero;\n}",
            "t.bif",
        )
        .unwrap_err();
        assert_eq!(err.spot.line, 5);
        assert_eq!(err.spot.node.as_deref(), Some("A"));
        assert!(err.to_string().contains("`zero`"), "{err}");
    }

    #[test]
    fn unterminated_comment_reports_its_opening_line() {
        let err = parse_document("variable A {}\n\n/* open\n", "t.bif").unwrap_err();
        assert_eq!(err.kind, BifErrorKind::UnterminatedComment);
        assert_eq!(err.spot.line, 3);
    }
}
