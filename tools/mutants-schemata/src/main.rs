//! Mutant schemata for cargo-mutants' own mutant list.
//!
//! `mutants-schemata rewrite IN.rs MUTANTS.json OUT.rs REGIONS.json` (driven by
//! `schemata.py` beside it; how and why: docs/testing.md, "Mutation testing by
//! schemata")
//!
//! MUTANTS.json: `[{"id": u32, "genre": str, "span": {...}, "replacement": str}, ...]`
//! (cargo-mutants' `--list --json` entries for IN.rs with an `id` added, id > 0).
//! Every listed mutant is placed behind `crate::__mutant_id() == id` so that one
//! build holds all of them; with the variable unset (id 0) the program is the
//! original one. Writes OUT.rs and REGIONS.json: `{"placed": [ids], "unmatched":
//! [ids], "regions": [{"ids": [..], "arm": bool, "start": [l, c], "end": [l, c]}]}`
//! with positions in OUT.rs (line 1-based, column 1-based), used to blame
//! compile errors on the mutant (arm) or the site that caused them.
use proc_macro2::{Span, TokenStream};
use quote::{quote, ToTokens};
use serde::{Deserialize, Serialize};
use std::collections::{BTreeSet, HashMap};
use syn::visit::Visit;
use syn::visit_mut::VisitMut;
use syn::{parse_quote, Expr};

#[derive(Deserialize, Clone)]
struct Pos {
    line: usize,
    column: usize,
}
#[derive(Deserialize, Clone)]
struct SpanJ {
    start: Pos,
}
#[derive(Deserialize, Clone)]
struct Mutant {
    id: u32,
    genre: String,
    span: SpanJ,
    replacement: String,
    /// Duplicate the operands instead of binding them (where a `let` breaks
    /// type inference): exact too, only one arm runs.
    #[serde(default)]
    dup: bool,
}

#[derive(Serialize)]
struct Region {
    ids: Vec<u32>,
    arm: bool,
    start: [usize; 2],
    end: [usize; 2],
}

#[derive(Serialize)]
struct Report {
    placed: Vec<u32>,
    unmatched: Vec<u32>,
    regions: Vec<Region>,
}

type Key = (usize, usize); // (line, 1-based column)

fn key(span: Span) -> Key {
    let s = span.start();
    (s.line, s.column + 1)
}

struct Rewriter {
    by_genre: HashMap<(String, Key), Vec<Mutant>>,
    placed: BTreeSet<u32>,
}

/// The switch at one site (numbered by its first mutant): returns the active
/// mutant and, in trace mode, records that the site was reached.
fn id_call(ms: &[Mutant]) -> TokenStream {
    let site = lit(ms.iter().map(|m| m.id).min().unwrap_or(0));
    quote!(crate::__mutant_at(#site))
}

fn lit(id: u32) -> syn::LitInt {
    syn::LitInt::new(&format!("{id}"), Span::call_site())
}

impl Rewriter {
    fn take(&mut self, genre: &str, k: Key) -> Vec<Mutant> {
        let v = self
            .by_genre
            .remove(&(genre.to_string(), k))
            .unwrap_or_default();
        for m in &v {
            self.placed.insert(m.id);
        }
        v
    }

    fn body(&mut self, block: &mut syn::Block, k: Option<Key>) {
        let Some(k) = k else {
            return;
        };
        let ms = self.take("FnValue", k);
        if ms.is_empty() {
            return;
        }
        let call = id_call(&ms);
        let arms = ms.iter().map(|m| {
            let id = lit(m.id);
            let repl: TokenStream = m.replacement.parse().expect("replacement parses");
            quote!(#id => return #repl,)
        });
        let stmt: syn::Stmt = parse_quote!(match #call { #(#arms)* _ => {} });
        block.stmts.insert(0, stmt);
    }
}

/// The start of a statement as cargo-mutants reports a body's start: the first
/// token, attributes included.
fn first_span(s: &syn::Stmt) -> Span {
    let ts = s.to_token_stream();
    ts.into_iter()
        .next()
        .map(|t| t.span())
        .unwrap_or_else(Span::call_site)
}

fn body_key(b: &syn::Block) -> Option<Key> {
    b.stmts.first().map(|s| key(first_span(s)))
}

/// `let` in a `&&` chain (`if let Some(x) = a && b`): not a value to bind.
fn has_let(e: &Expr) -> bool {
    match e {
        Expr::Let(_) => true,
        Expr::Binary(b) if matches!(b.op, syn::BinOp::And(_)) => {
            has_let(&b.left) || has_let(&b.right)
        }
        Expr::Paren(p) => has_let(&p.expr),
        _ => false,
    }
}

fn op_span(op: &syn::BinOp) -> Span {
    op.to_token_stream()
        .into_iter()
        .next()
        .map(|t| t.span())
        .unwrap_or_else(Span::call_site)
}

fn is_assign_op(op: &syn::BinOp) -> bool {
    use syn::BinOp::*;
    matches!(
        op,
        AddAssign(_)
            | SubAssign(_)
            | MulAssign(_)
            | DivAssign(_)
            | RemAssign(_)
            | BitXorAssign(_)
            | BitAndAssign(_)
            | BitOrAssign(_)
            | ShlAssign(_)
            | ShrAssign(_)
    )
}

fn is_arith(op: &syn::BinOp) -> bool {
    use syn::BinOp::*;
    matches!(
        op,
        Add(_)
            | Sub(_)
            | Mul(_)
            | Div(_)
            | Rem(_)
            | BitXor(_)
            | BitAnd(_)
            | BitOr(_)
            | Shl(_)
            | Shr(_)
    )
}

impl VisitMut for Rewriter {
    fn visit_item_fn_mut(&mut self, f: &mut syn::ItemFn) {
        let k = body_key(&f.block);
        syn::visit_mut::visit_item_fn_mut(self, f);
        self.body(&mut f.block, k);
    }
    fn visit_impl_item_fn_mut(&mut self, f: &mut syn::ImplItemFn) {
        let k = body_key(&f.block);
        syn::visit_mut::visit_impl_item_fn_mut(self, f);
        self.body(&mut f.block, k);
    }
    fn visit_trait_item_fn_mut(&mut self, f: &mut syn::TraitItemFn) {
        let k = f.default.as_ref().and_then(body_key);
        syn::visit_mut::visit_trait_item_fn_mut(self, f);
        if let Some(b) = &mut f.default {
            self.body(b, k);
        }
    }

    fn visit_arm_mut(&mut self, arm: &mut syn::Arm) {
        // Keys from the original spans, before the children are rewritten.
        let arm_key = key(arm
            .attrs
            .first()
            .map(|a| a.pound_token.span)
            .unwrap_or_else(|| first_tok(&arm.pat.to_token_stream())));
        let guard_key = arm
            .guard
            .as_ref()
            .map(|(_, g)| key(first_tok(&g.to_token_stream())));
        syn::visit_mut::visit_arm_mut(self, arm);
        if let Some(gk) = guard_key {
            let ms = self.take("MatchArmGuard", gk);
            if !ms.is_empty() {
                let call = id_call(&ms);
                let g = arm.guard.as_ref().unwrap().1.clone();
                let arms = ms.iter().map(|m| {
                    let id = lit(m.id);
                    let repl: TokenStream = m.replacement.parse().unwrap();
                    quote!(#id => #repl,)
                });
                let e: Expr = parse_quote!((match #call { #(#arms)* _ => (#g) }));
                *arm.guard.as_mut().unwrap().1 = e;
            }
        }
        let ms = self.take("MatchArm", arm_key);
        for m in ms {
            let id = lit(m.id);
            let call = id_call(std::slice::from_ref(&m));
            let keep: Expr = parse_quote!((#call != #id));
            let new = match arm.guard.take() {
                Some((if_, g)) => (if_, Box::new(parse_quote!(#keep && (#g)))),
                None => (Default::default(), Box::new(keep)),
            };
            arm.guard = Some(new);
        }
    }

    fn visit_expr_mut(&mut self, e: &mut Expr) {
        // Original keys first.
        let bin_key = match e {
            Expr::Binary(b) if !has_let(&b.left) && !has_let(&b.right) => Some(key(op_span(&b.op))),
            _ => None,
        };
        let un_key = match e {
            Expr::Unary(u) => Some(key(first_tok(&u.op.to_token_stream()))),
            _ => None,
        };
        let field_keys: Vec<Key> = match e {
            Expr::Struct(s) => s
                .fields
                .iter()
                .map(|f| key(first_tok(&f.to_token_stream())))
                .collect(),
            _ => vec![],
        };
        syn::visit_mut::visit_expr_mut(self, e);
        if let (Some(k), Expr::Binary(b)) = (bin_key, &*e) {
            let ms = self.take("BinaryOperator", k);
            if !ms.is_empty() {
                let call = id_call(&ms);
                let (l, r, op) = (&b.left, &b.right, &b.op);
                let new: Expr = if is_assign_op(op) {
                    let arms = ms.iter().map(|m| {
                        let id = lit(m.id);
                        let mop: TokenStream = m.replacement.parse().unwrap();
                        quote!(#id => { #l #mop #r; })
                    });
                    parse_quote!((match #call { #(#arms)* _ => { #l #op #r; } }))
                } else if is_arith(op) && !ms.iter().any(|m| m.dup) {
                    let arms = ms.iter().map(|m| {
                        let id = lit(m.id);
                        let mop: TokenStream = m.replacement.parse().unwrap();
                        quote!(#id => __mut_l #mop __mut_r,)
                    });
                    parse_quote!(({ let __mut_l = #l; let __mut_r = #r; match #call { #(#arms)* _ => __mut_l #op __mut_r } }))
                } else if matches!(op, syn::BinOp::And(_) | syn::BinOp::Or(_)) {
                    let arms = ms.iter().map(|m| {
                        let id = lit(m.id);
                        let mop: TokenStream = m.replacement.parse().unwrap();
                        quote!(#id => __mut_l #mop (#r),)
                    });
                    parse_quote!(({ let __mut_l: bool = #l; match #call { #(#arms)* _ => __mut_l #op (#r) } }))
                } else {
                    // Comparisons: duplicated operands (autoref, no moves).
                    let arms = ms.iter().map(|m| {
                        let id = lit(m.id);
                        let mop: TokenStream = m.replacement.parse().unwrap();
                        quote!(#id => (#l) #mop (#r),)
                    });
                    parse_quote!((match #call { #(#arms)* _ => (#l) #op (#r) }))
                };
                *e = new;
                return;
            }
        }
        if let (Some(k), Expr::Unary(u)) = (un_key, &*e) {
            let ms = self.take("UnaryOperator", k);
            if !ms.is_empty() {
                let call = id_call(&ms);
                let (op, inner) = (&u.op, &u.expr);
                if ms.iter().any(|m| m.dup) {
                    let arms = ms.iter().map(|m| {
                        let id = lit(m.id);
                        quote!(#id => (#inner),)
                    });
                    *e = parse_quote!((match #call { #(#arms)* _ => #op (#inner) }));
                    return;
                }
                let arms = ms.iter().map(|m| {
                    let id = lit(m.id);
                    quote!(#id => __mut_v,)
                });
                *e = parse_quote!(({ let __mut_v = #inner; match #call { #(#arms)* _ => #op __mut_v } }));
                return;
            }
        }
        if let Expr::Struct(s) = e {
            let Some(rest) = s.rest.clone() else { return };
            let path = s.path.clone();
            for (f, k) in s.fields.iter_mut().zip(field_keys) {
                let ms = self.take("StructField", k);
                if ms.is_empty() {
                    continue;
                }
                let call = id_call(&ms);
                let member = f.member.clone();
                let val = f.expr.clone();
                let arms = ms.iter().map(|m| {
                    let id = lit(m.id);
                    quote!(#id => { let __mut_b: &#path = &(#rest); ::core::clone::Clone::clone(&__mut_b.#member) },)
                });
                f.colon_token.get_or_insert_with(Default::default);
                f.expr = parse_quote!((match #call { #(#arms)* _ => #val }));
            }
        }
    }
}

fn first_tok(ts: &TokenStream) -> Span {
    ts.clone()
        .into_iter()
        .next()
        .map(|t| t.span())
        .unwrap_or_else(Span::call_site)
}

/// Finds, in the rewritten file, every schema `match crate::__mutant_id()`:
/// each numbered arm is a region of its id, the match (or the block of
/// `let __mut_*` bindings around it) a region of all its ids.
struct Locator {
    regions: Vec<Region>,
}

fn is_schema_match(m: &syn::ExprMatch) -> bool {
    if let Expr::Call(c) = &*m.expr {
        if let Expr::Path(p) = &*c.func {
            return p
                .path
                .segments
                .last()
                .is_some_and(|s| s.ident == "__mutant_at");
        }
    }
    false
}

fn arm_ids(m: &syn::ExprMatch) -> Vec<(u32, Span)> {
    m.arms
        .iter()
        .filter_map(|a| match &a.pat {
            syn::Pat::Lit(l) => match &l.lit {
                syn::Lit::Int(i) => {
                    Some((i.base10_parse().ok()?, span_of(&a.body.to_token_stream())))
                }
                _ => None,
            },
            _ => None,
        })
        .collect()
}

fn span_of(ts: &TokenStream) -> Span {
    let mut it = ts.clone().into_iter();
    let first = it.next().map(|t| t.span()).unwrap_or_else(Span::call_site);
    let last = ts
        .clone()
        .into_iter()
        .last()
        .map(|t| t.span())
        .unwrap_or(first);
    first.join(last).unwrap_or(first)
}

fn region(ids: Vec<u32>, arm: bool, s: Span) -> Region {
    let (a, b) = (s.start(), s.end());
    Region {
        ids,
        arm,
        start: [a.line, a.column + 1],
        end: [b.line, b.column + 1],
    }
}

impl<'a> Visit<'a> for Locator {
    fn visit_expr_block(&mut self, b: &'a syn::ExprBlock) {
        if let Some(syn::Stmt::Expr(Expr::Match(m), None)) = b.block.stmts.last() {
            if is_schema_match(m) {
                let ids = arm_ids(m).into_iter().map(|x| x.0).collect();
                self.regions
                    .push(region(ids, false, span_of(&b.to_token_stream())));
            }
        }
        syn::visit::visit_expr_block(self, b);
    }
    fn visit_expr_match(&mut self, m: &'a syn::ExprMatch) {
        if is_schema_match(m) {
            let ids = arm_ids(m);
            self.regions.push(region(
                ids.iter().map(|x| x.0).collect(),
                false,
                span_of(&m.to_token_stream()),
            ));
            for (id, s) in ids {
                self.regions.push(region(vec![id], true, s));
            }
        }
        syn::visit::visit_expr_match(self, m);
    }
    fn visit_expr_binary(&mut self, b: &'a syn::ExprBinary) {
        // `(crate::__mutant_id() != ID) && (guard)`: an arm deletion.
        if let syn::BinOp::Ne(_) = b.op {
            if let (Expr::Call(c), Expr::Lit(l)) = (&*b.left, &*b.right) {
                if let (Expr::Path(p), syn::Lit::Int(i)) = (&*c.func, &l.lit) {
                    if p.path
                        .segments
                        .last()
                        .is_some_and(|s| s.ident == "__mutant_at")
                    {
                        if let Ok(id) = i.base10_parse() {
                            self.regions.push(region(
                                vec![id],
                                true,
                                span_of(&b.to_token_stream()),
                            ));
                        }
                    }
                }
            }
        }
        syn::visit::visit_expr_binary(self, b);
    }
}

fn main() {
    let a: Vec<String> = std::env::args().collect();
    assert!(
        a.len() == 6 && a[1] == "rewrite",
        "usage: rewrite IN.rs MUTANTS.json OUT.rs REGIONS.json"
    );
    let src = std::fs::read_to_string(&a[2]).expect("read IN.rs");
    let ms: Vec<Mutant> =
        serde_json::from_str(&std::fs::read_to_string(&a[3]).expect("read MUTANTS.json"))
            .expect("parse MUTANTS.json");
    let mut by_genre: HashMap<(String, Key), Vec<Mutant>> = HashMap::new();
    for m in &ms {
        by_genre
            .entry((m.genre.clone(), (m.span.start.line, m.span.start.column)))
            .or_default()
            .push(m.clone());
    }
    let mut file = syn::parse_file(&src).expect("IN.rs parses");
    let mut rw = Rewriter {
        by_genre,
        placed: BTreeSet::new(),
    };
    rw.visit_file_mut(&mut file);
    let out = prettyplease::unparse(&file);
    let unmatched: Vec<u32> = ms
        .iter()
        .map(|m| m.id)
        .filter(|id| !rw.placed.contains(id))
        .collect();
    let re = syn::parse_file(&out).expect("rewritten file parses");
    let mut loc = Locator { regions: vec![] };
    loc.visit_file(&re);
    std::fs::write(&a[4], &out).expect("write OUT.rs");
    let rep = Report {
        placed: rw.placed.into_iter().collect(),
        unmatched,
        regions: loc.regions,
    };
    std::fs::write(&a[5], serde_json::to_string(&rep).unwrap()).expect("write REGIONS.json");
}
