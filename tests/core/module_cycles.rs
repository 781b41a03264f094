//! No import cycles between the files of any crate: for every `.rs` file under each crate's
//! `src/`, the modules it names (`use` trees and inline `crate::` / `super::` / `self::` paths,
//! inline `mod` blocks followed) are its edges, and the graph of files must have no cycle. A
//! module may name its ancestors' items (a child using its parent's types is no cycle).

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

/// The crates' source roots, relative to the repository.
const CRATES: [&str; 6] = [
    "src",
    "crates/occ3d-core/src",
    "crates/occ3d-synth/src",
    "crates/occ3d-render/src",
    "crates/occ3d-inspector/src",
    "crates/occ3d-python/src",
];

type Module = Vec<String>;

/// The module a file is, from its path below the crate's `src/`.
fn module_of(rel: &Path) -> Module {
    let mut parts: Vec<String> = rel
        .iter()
        .map(|p| p.to_string_lossy().into_owned())
        .collect();
    let last = parts.pop().expect("a file name");
    let stem = last.trim_end_matches(".rs");
    if !matches!(stem, "mod" | "lib" | "main") {
        parts.push(stem.to_string());
    }
    parts
}

fn rust_files(dir: &Path, out: &mut Vec<PathBuf>) {
    for entry in std::fs::read_dir(dir).unwrap() {
        let path = entry.unwrap().path();
        if path.is_dir() {
            rust_files(&path, out);
        } else if path.extension().is_some_and(|e| e == "rs") {
            out.push(path);
        }
    }
}

/// The code of a Rust file with comments, strings and character literals blanked out (their
/// length kept), so that braces and paths are found only in code.
fn code_only(text: &str) -> String {
    let b = text.as_bytes();
    let mut out = Vec::with_capacity(b.len());
    let mut i = 0;
    let blank = |out: &mut Vec<u8>, s: &[u8]| {
        out.extend(s.iter().map(|&c| if c == b'\n' { c } else { b' ' }))
    };
    while i < b.len() {
        if b[i..].starts_with(b"//") {
            let end = b[i..]
                .iter()
                .position(|&c| c == b'\n')
                .map_or(b.len(), |p| i + p);
            blank(&mut out, &b[i..end]);
            i = end;
        } else if b[i..].starts_with(b"/*") {
            let (mut depth, mut j) = (1, i + 2);
            while j < b.len() && depth > 0 {
                if b[j..].starts_with(b"/*") {
                    depth += 1;
                    j += 2;
                } else if b[j..].starts_with(b"*/") {
                    depth -= 1;
                    j += 2;
                } else {
                    j += 1;
                }
            }
            blank(&mut out, &b[i..j]);
            i = j;
        } else if b[i] == b'r'
            && matches!(b.get(i + 1), Some(b'#') | Some(b'"'))
            && (i == 0 || !b[i - 1].is_ascii_alphanumeric())
        {
            let hashes = b[i + 1..].iter().take_while(|&&c| c == b'#').count();
            if b.get(i + 1 + hashes) != Some(&b'"') {
                out.push(b[i]);
                i += 1;
                continue;
            }
            let close: Vec<u8> = std::iter::once(b'"')
                .chain(std::iter::repeat_n(b'#', hashes))
                .collect();
            let start = i + 2 + hashes;
            let end = b[start..]
                .windows(close.len())
                .position(|w| w == close.as_slice())
                .map_or(b.len(), |p| start + p + close.len());
            blank(&mut out, &b[i..end]);
            i = end;
        } else if b[i] == b'"' {
            let mut j = i + 1;
            while j < b.len() && b[j] != b'"' {
                j += if b[j] == b'\\' { 2 } else { 1 };
            }
            let end = (j + 1).min(b.len());
            blank(&mut out, &b[i..end]);
            i = end;
        } else if b[i] == b'\'' {
            // A character literal ('x', '\n', '\u{..}'), not a lifetime ('a).
            let end = if b.get(i + 1) == Some(&b'\\') {
                b[i + 2..]
                    .iter()
                    .position(|&c| c == b'\'')
                    .map(|p| i + 2 + p + 1)
            } else if b.get(i + 2) == Some(&b'\'') {
                Some(i + 3)
            } else {
                None
            };
            match end {
                Some(end) => {
                    blank(&mut out, &b[i..end]);
                    i = end;
                }
                None => {
                    out.push(b[i]);
                    i += 1;
                }
            }
        } else {
            out.push(b[i]);
            i += 1;
        }
    }
    String::from_utf8(out).expect("ASCII blanks in UTF-8")
}

/// The full paths of a `use` tree (`a::{b, c::{d, e}}` gives `a::b`, `a::c::d`, `a::c::e`).
fn expand_use(tree: &str) -> Vec<String> {
    // Renames (`x as y`) dropped, then the whitespace.
    let mut words: Vec<&str> = Vec::new();
    let mut tokens = tree.split_whitespace().peekable();
    while let Some(t) = tokens.next() {
        if t == "as" {
            // Keep what closes the rename's item (`y},` keeps `},`).
            if let Some(name) = tokens.next() {
                let tail = name.trim_start_matches(|c: char| c.is_alphanumeric() || c == '_');
                words.push(tail);
            }
        } else {
            words.push(t);
        }
    }
    let tree: String = words.concat();
    fn go(prefix: &str, tree: &str, out: &mut Vec<String>) {
        match tree.find('{') {
            None => out.push(format!("{prefix}{tree}")),
            Some(open) => {
                let head = &tree[..open];
                let inner = &tree[open + 1..tree.rfind('}').unwrap_or(tree.len())];
                let mut depth = 0;
                let mut start = 0;
                for (k, ch) in inner.char_indices() {
                    match ch {
                        '{' => depth += 1,
                        '}' => depth -= 1,
                        ',' if depth == 0 => {
                            go(&format!("{prefix}{head}"), &inner[start..k], out);
                            start = k + 1;
                        }
                        _ => {}
                    }
                }
                if start < inner.len() {
                    go(&format!("{prefix}{head}"), &inner[start..], out);
                }
            }
        }
    }
    let mut out = Vec::new();
    go("", &tree, &mut out);
    out
}

/// Every path a file's code names, each with the module whose scope it is written in (inline
/// `mod x { .. }` blocks opened).
fn paths_named(code: &str, file_module: &Module) -> Vec<(Module, String)> {
    let bytes = code.as_bytes();
    let mut scope: Vec<(Module, usize)> = vec![(file_module.clone(), usize::MAX)];
    let mut depth = 0usize;
    let mut out = Vec::new();
    let mut i = 0;
    let ident = |s: &str| s.chars().all(|c| c.is_alphanumeric() || c == '_') && !s.is_empty();
    while i < bytes.len() {
        let rest = &code[i..];
        let at_word = i == 0 || !(bytes[i - 1].is_ascii_alphanumeric() || bytes[i - 1] == b'_');
        match bytes[i] {
            b'{' => {
                depth += 1;
                i += 1;
                continue;
            }
            b'}' => {
                if scope.last().is_some_and(|(_, d)| *d == depth) {
                    scope.pop();
                }
                depth = depth.saturating_sub(1);
                i += 1;
                continue;
            }
            _ => {}
        }
        let current = scope.last().expect("the file's scope").0.clone();
        if at_word && rest.starts_with("mod ") {
            let after = rest[4..].trim_start();
            let name: String = after
                .chars()
                .take_while(|c| c.is_alphanumeric() || *c == '_')
                .collect();
            let tail = after[name.len()..].trim_start();
            if ident(&name) && tail.starts_with('{') {
                let mut m = current.clone();
                m.push(name.clone());
                let open = i
                    + 4
                    + (rest[4..].len() - after.len())
                    + name.len()
                    + (after.len() - name.len() - tail.len());
                depth += 1;
                scope.push((m, depth));
                i = open + 1;
                continue;
            }
        }
        if at_word && rest.starts_with("use ") {
            let end = rest.find(';').unwrap_or(rest.len());
            for p in expand_use(&rest[4..end]) {
                out.push((current.clone(), p));
            }
            i += end;
            continue;
        }
        if at_word
            && (rest.starts_with("crate::")
                || rest.starts_with("super::")
                || rest.starts_with("self::"))
        {
            let path: String = rest
                .chars()
                .take_while(|c| c.is_alphanumeric() || *c == '_' || *c == ':')
                .collect();
            out.push((current.clone(), path.trim_end_matches(':').to_string()));
            i += path.len().max(1);
            continue;
        }
        i += 1;
    }
    out
}

/// The module file a path written in `scope` refers to: the deepest known module it names.
fn resolve(scope: &Module, path: &str, modules: &BTreeSet<Module>) -> Option<Module> {
    let mut segments = path.split("::").filter(|s| !s.is_empty());
    let mut at: Module = match segments.next()? {
        "crate" => Vec::new(),
        "self" => scope.clone(),
        "super" => {
            let mut m = scope.clone();
            m.pop()?;
            m
        }
        _ => return None, // an external crate or std
    };
    for s in segments {
        match s {
            "super" => {
                at.pop()?;
            }
            "self" => {}
            _ => {
                let mut next = at.clone();
                next.push(s.to_string());
                if modules.contains(&next) {
                    at = next;
                } else {
                    break;
                }
            }
        }
    }
    Some(at)
}

/// Strongly connected components of more than one file.
fn cycles(edges: &BTreeMap<Module, BTreeSet<Module>>) -> Vec<Vec<Module>> {
    struct Tarjan<'a> {
        edges: &'a BTreeMap<Module, BTreeSet<Module>>,
        index: BTreeMap<Module, usize>,
        low: BTreeMap<Module, usize>,
        stack: Vec<Module>,
        on_stack: BTreeSet<Module>,
        next: usize,
        out: Vec<Vec<Module>>,
    }
    impl Tarjan<'_> {
        fn visit(&mut self, v: &Module) {
            self.index.insert(v.clone(), self.next);
            self.low.insert(v.clone(), self.next);
            self.next += 1;
            self.stack.push(v.clone());
            self.on_stack.insert(v.clone());
            for w in self.edges.get(v).cloned().unwrap_or_default() {
                if !self.index.contains_key(&w) {
                    self.visit(&w);
                    let l = self.low[v].min(self.low[&w]);
                    self.low.insert(v.clone(), l);
                } else if self.on_stack.contains(&w) {
                    let l = self.low[v].min(self.index[&w]);
                    self.low.insert(v.clone(), l);
                }
            }
            if self.low[v] == self.index[v] {
                let mut component = Vec::new();
                while let Some(w) = self.stack.pop() {
                    self.on_stack.remove(&w);
                    let done = w == *v;
                    component.push(w);
                    if done {
                        break;
                    }
                }
                if component.len() > 1 {
                    component.sort();
                    self.out.push(component);
                }
            }
        }
    }
    let mut t = Tarjan {
        edges,
        index: BTreeMap::new(),
        low: BTreeMap::new(),
        stack: Vec::new(),
        on_stack: BTreeSet::new(),
        next: 0,
        out: Vec::new(),
    };
    for v in edges.keys() {
        if !t.index.contains_key(v) {
            t.visit(v);
        }
    }
    t.out
}

/// The file-level import graph of one crate: each file's module and the modules it names,
/// ancestors left out.
fn import_graph(src: &Path) -> BTreeMap<Module, BTreeSet<Module>> {
    let mut files = Vec::new();
    rust_files(src, &mut files);
    let modules: BTreeSet<Module> = files
        .iter()
        .map(|f| module_of(f.strip_prefix(src).unwrap()))
        .collect();
    let mut edges: BTreeMap<Module, BTreeSet<Module>> = BTreeMap::new();
    for file in &files {
        let me = module_of(file.strip_prefix(src).unwrap());
        let code = code_only(&std::fs::read_to_string(file).unwrap());
        let entry = edges.entry(me.clone()).or_default();
        for (scope, path) in paths_named(&code, &me) {
            let Some(target) = resolve(&scope, &path, &modules) else {
                continue;
            };
            // A module may name its ancestors (and itself).
            if me.starts_with(&target) {
                continue;
            }
            entry.insert(target);
        }
    }
    edges
}

fn show(m: &Module) -> String {
    if m.is_empty() {
        "(crate root)".into()
    } else {
        m.join("::")
    }
}

#[test]
fn no_crate_has_an_import_cycle_between_its_files() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut found = Vec::new();
    for krate in CRATES {
        let graph = import_graph(&root.join(krate));
        assert!(graph.len() > 3, "{krate}: too few files found");
        for cycle in cycles(&graph) {
            let names: Vec<String> = cycle.iter().map(show).collect();
            found.push(format!("{krate}: {}", names.join(" <-> ")));
        }
    }
    assert!(
        found.is_empty(),
        "import cycles between files:\n{}",
        found.join("\n")
    );
}

#[test]
fn the_cycle_finder_finds_a_planted_cycle_and_follows_inline_modules() {
    let dir = crate::common::temp_dir("cycles");
    let src = dir.path();
    std::fs::create_dir_all(src.join("a")).unwrap();
    std::fs::write(src.join("lib.rs"), "mod a; mod b; mod c;\n").unwrap();
    // a/mod.rs names b; b names a::x through a grouped use; c names b only in a comment and a
    // string, and its tests name c itself through super.
    std::fs::write(
        src.join("a/mod.rs"),
        "pub mod x;\nfn f() { crate::b::g(); }\n",
    )
    .unwrap();
    std::fs::write(
        src.join("a/x.rs"),
        "use super::super::c;\nuse super::*; // a child may name its ancestors\nfn h() { crate::b::g() }\n",
    )
    .unwrap();
    std::fs::write(
        src.join("b.rs"),
        "use crate::{a::{x::Y as Z}, c};\npub fn g() {}\n",
    )
    .unwrap();
    std::fs::write(
        src.join("c.rs"),
        "// crate::b::g\nconst S: &str = \"crate::b::g\";\n#[cfg(test)]\nmod tests {\n    use super::*;\n}\n",
    )
    .unwrap();
    let graph = import_graph(src);
    let m = |s: &str| -> Module {
        s.split("::")
            .filter(|p| !p.is_empty())
            .map(String::from)
            .collect()
    };
    assert_eq!(
        graph[&m("c")],
        BTreeSet::new(),
        "comments, strings and a test's super are no edges"
    );
    assert_eq!(graph[&m("b")], [m("a::x"), m("c")].into_iter().collect());
    assert_eq!(graph[&m("a::x")], [m("b"), m("c")].into_iter().collect());
    assert_eq!(graph[&m("a")], [m("b")].into_iter().collect());
    assert_eq!(cycles(&graph), vec![vec![m("a::x"), m("b")]]);
    assert_eq!(expand_use("crate::scene as s"), ["crate::scene"]);
    assert_eq!(
        expand_use("super::{x as y, z::{W, V as U}}"),
        ["super::x", "super::z::W", "super::z::V"]
    );
}
