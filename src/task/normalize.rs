//! ADL normalisation: the lifted domain and problem rewritten into rules whose bodies are
//! conjunctions of literals.
//!
//! Conditions go to negation normal form (`imply a b` is `(or (not a) b)`); universal
//! quantifiers are expanded over the typed objects; disjunctions and existentials become
//! fresh derived predicates (`@or3`, `@exists4`, named with `@` so they never clash with
//! user names) whose arguments are the free variables of the subformula. Equality between
//! two known objects is decided here; the rest is checked when parameters are bound. Effects
//! are flattened into conditional effects with their own (`forall`) variables.

use hashbrown::{HashMap, HashSet};
use std::sync::Arc;

use crate::pddl::ast::{
    Atom, Condition, ConditionKind, CostExpr, Domain, Effect, EffectKind, Metric, Parameter,
    Problem, Term, TypeRef,
};
use crate::pddl::source::{Location, SourceFile, Span};
use crate::pddl::types::{Universe, type_names};

use super::error::GroundError;

/// The most instances one quantifier expansion may produce before grounding gives up.
pub(crate) const EXPANSION_LIMIT: usize = 2_000_000;

/// Most axiom instances a universal quantifier over a disjunction may expand to (see
/// `Normalizer::expansion_too_large`).
const FORALL_EXPANSION_LIMIT: usize = 100_000;

/// Objects a variable may take: a list for enumeration and a membership table for checks.
#[derive(Debug)]
pub(crate) struct ObjectSet {
    /// Object ids in declaration order.
    pub list: Vec<u32>,
    /// `member[o]` is true when object `o` is in the set.
    pub member: Vec<bool>,
}

impl ObjectSet {
    /// True if object `o` belongs to the set.
    #[inline]
    pub fn contains(&self, o: u32) -> bool {
        self.member.get(o as usize).copied().unwrap_or(false)
    }
}

/// A variable of a rule: its name (for messages) and the objects it ranges over.
#[derive(Clone, Debug)]
pub(crate) struct VarInfo {
    /// The variable, with its `?`.
    pub name: String,
    /// The objects of its type.
    pub domain: Arc<ObjectSet>,
}

/// An argument of a lifted atom: a rule variable or an object.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub(crate) enum Arg {
    /// Index into the rule's variables.
    Var(u32),
    /// Object id.
    Obj(u32),
}

/// A lifted atom over interned predicates and objects.
#[derive(Clone, Debug)]
pub(crate) struct LiftedAtom {
    /// Predicate id.
    pub pred: u32,
    /// Arguments.
    pub args: Vec<Arg>,
    /// Where the atom (or the subformula a fresh predicate stands for) was written.
    pub span: Span,
}

/// A conjunction of lifted literals and (in)equalities.
#[derive(Clone, Debug, Default)]
pub(crate) struct Body {
    /// Atoms that must hold.
    pub pos: Vec<LiftedAtom>,
    /// Atoms that must not hold.
    pub neg: Vec<LiftedAtom>,
    /// Pairs that must be the same object.
    pub eq: Vec<(Arg, Arg)>,
    /// Pairs that must be different objects.
    pub neq: Vec<(Arg, Arg)>,
}

/// What a predicate is, which decides where its atoms live in the ground task.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum PredKind {
    /// Never changed by an action: evaluated against the initial state while grounding.
    Static,
    /// Added or deleted by some action: a state bit.
    Fluent,
    /// Computed by axioms.
    Derived,
}

/// An interned predicate.
#[derive(Clone, Debug)]
pub(crate) struct PredInfo {
    /// Lower-case name (`@...` for compiled ones).
    pub name: String,
    /// Static, fluent or derived.
    pub kind: PredKind,
    /// For compiled predicates, the file and span of the subformula it stands for.
    pub origin: Option<(Arc<SourceFile>, Span)>,
    /// For compiled predicates, the user-visible rule or action it was compiled from.
    pub owner: Option<String>,
}

/// A cost contribution `(increase (total-cost) X)`.
#[derive(Clone, Debug)]
pub(crate) enum CostTerm {
    /// A constant.
    Number(f64),
    /// A function of the action's arguments, looked up in the init values.
    Function {
        /// Function name.
        name: String,
        /// Arguments over the action's variables.
        args: Vec<Arg>,
        /// The function term.
        span: Span,
    },
}

/// A flattened effect: for every binding of `vars` satisfying `condition`, delete `del` and
/// add `add`.
#[derive(Clone, Debug, Default)]
pub(crate) struct LiftedEffect {
    /// Variables introduced by `forall`, numbered after the action's parameters.
    pub vars: Vec<VarInfo>,
    /// The effect condition (empty when unconditional).
    pub condition: Body,
    /// Atoms made true.
    pub add: Vec<LiftedAtom>,
    /// Atoms made false.
    pub del: Vec<LiftedAtom>,
}

/// A normalised action schema.
#[derive(Clone, Debug)]
pub(crate) struct ActionSchema {
    /// Schema name.
    pub name: String,
    /// The parameters (rule variables `0..n`).
    pub params: Vec<VarInfo>,
    /// The precondition.
    pub precondition: Body,
    /// The flattened effects.
    pub effects: Vec<LiftedEffect>,
    /// The cost terms (summed).
    pub cost: Vec<CostTerm>,
    /// The whole action.
    pub span: Span,
}

/// A normalised axiom rule `head <- body`; the head's arguments are variables `0..k`.
#[derive(Clone, Debug)]
pub(crate) struct AxiomRule {
    /// The derived atom.
    pub head: LiftedAtom,
    /// Head variables first, then the body's existential variables.
    pub vars: Vec<VarInfo>,
    /// The body.
    pub body: Body,
}

/// The domain and problem after normalisation, over interned names.
#[derive(Debug)]
pub(crate) struct NormalTask {
    /// Object names by id.
    pub objects: Vec<String>,
    /// Predicates by id.
    pub preds: Vec<PredInfo>,
    /// Action schemas whose precondition is not statically false.
    pub actions: Vec<ActionSchema>,
    /// Names of the schemas whose precondition is statically false (e.g. `(= a b)`).
    pub impossible_actions: Vec<String>,
    /// Axiom rules, user and compiled.
    pub axioms: Vec<AxiomRule>,
    /// The goal; `None` when it is statically false.
    pub goal: Option<Body>,
    /// Initial atoms as `(predicate, objects)`, duplicates removed.
    pub init: Vec<(u32, Vec<u32>)>,
    /// Initial function values by name and objects.
    pub init_values: HashMap<(String, Vec<u32>), f64>,
    /// True when the problem minimises total-cost.
    pub has_costs: bool,
    /// The domain file.
    pub domain_file: Arc<SourceFile>,
}

impl NormalTask {
    /// The predicate's name.
    pub fn pred_name(&self, pred: u32) -> &str {
        self.preds
            .get(pred as usize)
            .map_or("?", |p| p.name.as_str())
    }

    /// The predicate's kind.
    pub fn pred_kind(&self, pred: u32) -> PredKind {
        self.preds
            .get(pred as usize)
            .map_or(PredKind::Static, |p| p.kind)
    }

    /// The object's name.
    pub fn object_name(&self, o: u32) -> &str {
        self.objects.get(o as usize).map_or("?", String::as_str)
    }

    /// A lifted atom in PDDL syntax, with variables named from `vars`; compiled predicates
    /// print as the subformula they stand for.
    pub fn lifted_text(&self, atom: &LiftedAtom, vars: &[VarInfo]) -> String {
        if let Some(PredInfo {
            origin: Some((file, span)),
            ..
        }) = self.preds.get(atom.pred as usize)
        {
            return squash_whitespace(file.slice(*span));
        }
        let mut s = format!("({}", self.pred_name(atom.pred));
        for a in &atom.args {
            s.push(' ');
            match *a {
                Arg::Var(v) => s.push_str(vars.get(v as usize).map_or("?", |x| x.name.as_str())),
                Arg::Obj(o) => s.push_str(self.object_name(o)),
            }
        }
        s.push(')');
        s
    }
}

/// Source text on one line with runs of whitespace (and comments) collapsed.
pub(crate) fn squash_whitespace(text: &str) -> String {
    let mut out = String::new();
    for line in text.lines() {
        let code = line.split(';').next().unwrap_or("");
        for word in code.split_whitespace() {
            if !out.is_empty() && !out.ends_with('(') && !word.starts_with(')') {
                out.push(' ');
            }
            out.push_str(word);
        }
    }
    out
}

/// A condition in negation normal form, still over the AST's names.
#[derive(Clone, Debug)]
enum Nnf<'a> {
    True,
    False,
    Lit(bool, &'a Atom),
    Eq(bool, &'a Term, &'a Term),
    And(Vec<Nnf<'a>>),
    Or(Vec<Nnf<'a>>, Span),
    Exists(&'a [Parameter], Box<Nnf<'a>>, Span),
    Forall(&'a [Parameter], Box<Nnf<'a>>, Span),
}

/// `c`, negated when `negated`, with negations pushed down to atoms and equalities.
fn nnf(c: &Condition, negated: bool) -> Nnf<'_> {
    match &c.kind {
        ConditionKind::True => {
            if negated {
                Nnf::False
            } else {
                Nnf::True
            }
        }
        ConditionKind::Atom(a) => Nnf::Lit(!negated, a),
        ConditionKind::Equal(a, b) => Nnf::Eq(!negated, a, b),
        ConditionKind::Not(inner) => nnf(inner, !negated),
        ConditionKind::And(cs) => {
            let items = cs.iter().map(|x| nnf(x, negated)).collect();
            if negated {
                Nnf::Or(items, c.span)
            } else {
                Nnf::And(items)
            }
        }
        ConditionKind::Or(cs) => {
            let items = cs.iter().map(|x| nnf(x, negated)).collect();
            if negated {
                Nnf::And(items)
            } else {
                Nnf::Or(items, c.span)
            }
        }
        ConditionKind::Imply(a, b) => {
            if negated {
                Nnf::And(vec![nnf(a, false), nnf(b, true)])
            } else {
                Nnf::Or(vec![nnf(a, true), nnf(b, false)], c.span)
            }
        }
        ConditionKind::Exists(ps, body) => {
            if negated {
                Nnf::Forall(ps, Box::new(nnf(body, true)), c.span)
            } else {
                Nnf::Exists(ps, Box::new(nnf(body, false)), c.span)
            }
        }
        ConditionKind::Forall(ps, body) => {
            if negated {
                Nnf::Exists(ps, Box::new(nnf(body, true)), c.span)
            } else {
                Nnf::Forall(ps, Box::new(nnf(body, false)), c.span)
            }
        }
    }
}

/// The negation of `f`, in negation normal form (`span` for new disjunctions).
fn negate<'a>(f: &Nnf<'a>, span: Span) -> Nnf<'a> {
    match f {
        Nnf::True => Nnf::False,
        Nnf::False => Nnf::True,
        Nnf::Lit(positive, a) => Nnf::Lit(!positive, a),
        Nnf::Eq(positive, a, b) => Nnf::Eq(!positive, a, b),
        Nnf::And(items) => Nnf::Or(items.iter().map(|i| negate(i, span)).collect(), span),
        Nnf::Or(items, _) => Nnf::And(items.iter().map(|i| negate(i, span)).collect()),
        Nnf::Exists(ps, body, s) => Nnf::Forall(ps, Box::new(negate(body, span)), *s),
        Nnf::Forall(ps, body, s) => Nnf::Exists(ps, Box::new(negate(body, span)), *s),
    }
}

/// Whether `f` is a conjunction of literals (possibly under universal quantifiers), which
/// expands to literals without axioms of its own.
fn is_conjunctive(f: &Nnf<'_>) -> bool {
    match f {
        Nnf::True | Nnf::False | Nnf::Lit(..) | Nnf::Eq(..) => true,
        Nnf::And(items) => items.iter().all(is_conjunctive),
        Nnf::Or(items, _) => items.len() <= 1 && items.iter().all(is_conjunctive),
        Nnf::Forall(_, body, _) => is_conjunctive(body),
        Nnf::Exists(..) => false,
    }
}

/// The variables of `f` not bound inside it, in no particular order.
fn free_vars<'a>(f: &Nnf<'a>, bound: &mut Vec<&'a str>, out: &mut HashSet<&'a str>) {
    let term = |t: &'a Term, bound: &Vec<&'a str>, out: &mut HashSet<&'a str>| {
        if let Term::Variable(n) = t {
            if !bound.contains(&n.as_str()) {
                out.insert(n.as_str());
            }
        }
    };
    match f {
        Nnf::True | Nnf::False => {}
        Nnf::Lit(_, a) => {
            for t in &a.args {
                term(t, bound, out);
            }
        }
        Nnf::Eq(_, a, b) => {
            term(a, bound, out);
            term(b, bound, out);
        }
        Nnf::And(items) | Nnf::Or(items, _) => {
            for i in items {
                free_vars(i, bound, out);
            }
        }
        Nnf::Exists(ps, body, _) | Nnf::Forall(ps, body, _) => {
            let n = bound.len();
            bound.extend(ps.iter().map(|p| p.var.as_str()));
            free_vars(body, bound, out);
            bound.truncate(n);
        }
    }
}

/// Which file a formula comes from, for spans in messages.
#[derive(Clone, Copy)]
enum FileRef {
    Domain,
    Problem,
}

/// The normaliser's working state.
struct Normalizer<'a> {
    universe: &'a Universe,
    domain_file: Arc<SourceFile>,
    problem_file: Arc<SourceFile>,
    objects: Vec<String>,
    object_ids: HashMap<String, u32>,
    preds: Vec<PredInfo>,
    pred_ids: HashMap<String, u32>,
    fluent_names: HashSet<String>,
    derived_names: HashSet<String>,
    type_cache: HashMap<String, Arc<ObjectSet>>,
    axioms: Vec<AxiomRule>,
    fresh_counter: usize,
    /// The user-visible rule or action being normalised (for compiled predicates' owners).
    owner: String,
    file: FileRef,
}

/// Normalises `domain` bound to `problem`.
pub(crate) fn normalize(domain: &Domain, problem: &Problem) -> Result<NormalTask, GroundError> {
    let universe = Universe::new(domain, problem);
    let objects: Vec<String> = universe.objects().to_vec();
    let object_ids = objects
        .iter()
        .enumerate()
        .map(|(i, o)| (o.clone(), i as u32))
        .collect();
    let mut fluent_names = HashSet::new();
    for a in &domain.actions {
        collect_effect_predicates(&a.effect, &mut fluent_names);
    }
    let derived_names: HashSet<String> = domain
        .derived
        .iter()
        .map(|d| d.predicate.text.clone())
        .collect();
    let mut n = Normalizer {
        universe: &universe,
        domain_file: Arc::clone(&domain.file),
        problem_file: Arc::clone(&problem.file),
        objects,
        object_ids,
        preds: Vec::new(),
        pred_ids: HashMap::new(),
        fluent_names,
        derived_names,
        type_cache: HashMap::new(),
        axioms: Vec::new(),
        fresh_counter: 0,
        owner: String::new(),
        file: FileRef::Domain,
    };
    // Declared predicates first so their ids follow declaration order.
    for p in &domain.predicates {
        n.pred_id(p.name.as_str());
    }

    for d in &domain.derived {
        n.owner = d.predicate.text.clone();
        let head_pred = n.pred_id(d.predicate.as_str());
        let mut scope: Vec<VarInfo> = Vec::new();
        for p in &d.params {
            let domain = n.objects_of(&p.ty);
            scope.push(VarInfo {
                name: p.var.text.clone(),
                domain,
            });
        }
        let head = LiftedAtom {
            pred: head_pred,
            args: (0..scope.len() as u32).map(Arg::Var).collect(),
            span: d.span,
        };
        let f = nnf(&d.body, false);
        for (vars, body) in n.rule_bodies(&f, &scope)? {
            n.axioms.push(AxiomRule {
                head: head.clone(),
                vars,
                body,
            });
        }
    }

    let mut actions = Vec::new();
    let mut impossible_actions = Vec::new();
    for a in &domain.actions {
        n.owner = a.name.text.clone();
        let mut scope: Vec<VarInfo> = Vec::new();
        for p in &a.params {
            let domain = n.objects_of(&p.ty);
            scope.push(VarInfo {
                name: p.var.text.clone(),
                domain,
            });
        }
        let mut precondition = Body::default();
        if !n.conjunction(&nnf(&a.precondition, false), &mut scope, &mut precondition)? {
            impossible_actions.push(a.name.text.clone());
            continue;
        }
        let nparams = scope.len();
        let mut effects = Vec::new();
        let mut cost = Vec::new();
        let mut top = LiftedEffect::default();
        n.flatten_effect(
            &a.effect,
            &mut scope,
            nparams,
            &Body::default(),
            false,
            &mut top,
            &mut effects,
            &mut cost,
        )?;
        effects.insert(0, top);
        effects.retain(|e| !e.add.is_empty() || !e.del.is_empty());
        actions.push(ActionSchema {
            name: a.name.text.clone(),
            params: scope,
            precondition,
            effects,
            cost,
            span: a.span,
        });
    }

    n.file = FileRef::Problem;
    n.owner = "the goal".to_string();
    let mut goal_body = Body::default();
    let goal = if n.conjunction(&nnf(&problem.goal, false), &mut Vec::new(), &mut goal_body)? {
        Some(goal_body)
    } else {
        None
    };

    let mut init = Vec::new();
    let mut seen = HashSet::new();
    for atom in &problem.init {
        if n.derived_names.contains(atom.predicate.as_str()) {
            return Err(GroundError::DerivedInInit {
                predicate: atom.predicate.text.clone(),
                location: n.location(atom.span),
            });
        }
        let pred = n.pred_id(atom.predicate.as_str());
        let mut args = Vec::with_capacity(atom.args.len());
        for t in &atom.args {
            args.push(n.object(t.name())?);
        }
        if seen.insert((pred, args.clone())) {
            init.push((pred, args));
        }
    }
    let mut init_values = HashMap::new();
    for v in &problem.init_values {
        let mut args = Vec::with_capacity(v.function.args.len());
        for t in &v.function.args {
            args.push(n.object(t.name())?);
        }
        init_values.insert((v.function.name.text.clone(), args), v.value);
    }
    let has_costs = matches!(problem.metric, Some(Metric::MinimizeTotalCost(_)));

    Ok(NormalTask {
        objects: n.objects,
        preds: n.preds,
        actions,
        impossible_actions,
        axioms: n.axioms,
        goal,
        init,
        init_values,
        has_costs,
        domain_file: n.domain_file,
    })
}

/// Adds the names of the predicates `e` adds or deletes.
fn collect_effect_predicates(e: &Effect, out: &mut HashSet<String>) {
    match &e.kind {
        EffectKind::And(es) => es.iter().for_each(|x| collect_effect_predicates(x, out)),
        EffectKind::Add(a) | EffectKind::Delete(a) => {
            out.insert(a.predicate.text.clone());
        }
        EffectKind::Forall(_, x) | EffectKind::When(_, x) => collect_effect_predicates(x, out),
        EffectKind::IncreaseCost(_) => {}
    }
}

impl Normalizer<'_> {
    fn location(&self, span: Span) -> Location {
        let file = match self.file {
            FileRef::Domain => &self.domain_file,
            FileRef::Problem => &self.problem_file,
        };
        Location {
            file: Arc::clone(file),
            span,
        }
    }

    fn pred_id(&mut self, name: &str) -> u32 {
        if let Some(&id) = self.pred_ids.get(name) {
            return id;
        }
        let kind = if self.derived_names.contains(name) {
            PredKind::Derived
        } else if self.fluent_names.contains(name) {
            PredKind::Fluent
        } else {
            PredKind::Static
        };
        let id = self.preds.len() as u32;
        self.preds.push(PredInfo {
            name: name.to_string(),
            kind,
            origin: None,
            owner: None,
        });
        self.pred_ids.insert(name.to_string(), id);
        id
    }

    fn objects_of(&mut self, ty: &TypeRef) -> Arc<ObjectSet> {
        let key = type_names(ty).join(" ");
        if let Some(set) = self.type_cache.get(&key) {
            return Arc::clone(set);
        }
        let mut member = vec![false; self.objects.len()];
        let mut list = Vec::new();
        for name in self.universe.objects_of(ty) {
            if let Some(&id) = self.object_ids.get(name) {
                if let Some(m) = member.get_mut(id as usize) {
                    if !*m {
                        *m = true;
                        list.push(id);
                    }
                }
            }
        }
        let set = Arc::new(ObjectSet { list, member });
        self.type_cache.insert(key, Arc::clone(&set));
        set
    }

    fn object(&self, name: &crate::pddl::ast::Name) -> Result<u32, GroundError> {
        self.object_ids
            .get(name.as_str())
            .copied()
            .ok_or_else(|| GroundError::UnknownObject {
                name: name.text.clone(),
                location: self.location(name.span),
            })
    }

    fn term(&self, t: &Term, scope: &[VarInfo]) -> Result<Arg, GroundError> {
        match t {
            Term::Constant(n) => self.object(n).map(Arg::Obj),
            Term::Variable(n) => scope
                .iter()
                .rposition(|v| v.name == n.text)
                .map(|i| Arg::Var(i as u32))
                .ok_or_else(|| GroundError::UnboundVariable {
                    name: n.text.clone(),
                    location: self.location(n.span),
                }),
        }
    }

    fn atom(&mut self, a: &Atom, scope: &[VarInfo]) -> Result<LiftedAtom, GroundError> {
        let pred = self.pred_id(a.predicate.as_str());
        let mut args = Vec::with_capacity(a.args.len());
        for t in &a.args {
            args.push(self.term(t, scope)?);
        }
        Ok(LiftedAtom {
            pred,
            args,
            span: a.span,
        })
    }

    /// Adds the literals of `f` to `out`; false when `f` is statically false.
    fn conjunction(
        &mut self,
        f: &Nnf<'_>,
        scope: &mut Vec<VarInfo>,
        out: &mut Body,
    ) -> Result<bool, GroundError> {
        match f {
            Nnf::True => Ok(true),
            Nnf::False => Ok(false),
            Nnf::Lit(positive, a) => {
                let atom = self.atom(a, scope)?;
                if *positive {
                    out.pos.push(atom);
                } else {
                    out.neg.push(atom);
                }
                Ok(true)
            }
            Nnf::Eq(positive, a, b) => {
                let (a, b) = (self.term(a, scope)?, self.term(b, scope)?);
                match (a, b) {
                    (Arg::Obj(x), Arg::Obj(y)) => Ok((x == y) == *positive),
                    (Arg::Var(x), Arg::Var(y)) if x == y => Ok(*positive),
                    _ => {
                        if *positive {
                            out.eq.push((a, b));
                        } else {
                            out.neq.push((a, b));
                        }
                        Ok(true)
                    }
                }
            }
            Nnf::And(items) => {
                // Static siblings bound what a compiled universal quantifier must be
                // evaluated for (see `negated_exists`).
                let context: Vec<&Atom> = items
                    .iter()
                    .filter_map(|item| match item {
                        Nnf::Lit(true, a) if self.is_static(a) => Some(*a),
                        _ => None,
                    })
                    .collect();
                for item in items {
                    let holds = match item {
                        Nnf::Forall(params, body, span)
                            if self.expansion_too_large(params, body, scope) =>
                        {
                            self.negated_exists(params, body, *span, &context, scope, out)?
                        }
                        _ => self.conjunction(item, scope, out)?,
                    };
                    if !holds {
                        return Ok(false);
                    }
                }
                Ok(true)
            }
            Nnf::Or(items, _) if items.len() == 1 => match items.first() {
                Some(only) => self.conjunction(only, scope, out),
                None => Ok(false),
            },
            Nnf::Or(..) | Nnf::Exists(..) => match self.fresh_atom(f, scope)? {
                Some(atom) => {
                    out.pos.push(atom);
                    Ok(true)
                }
                None => Ok(false),
            },
            Nnf::Forall(params, body, span) if self.expansion_too_large(params, body, scope) => {
                self.negated_exists(params, body, *span, &[], scope, out)
            }
            Nnf::Forall(params, body, span) => {
                let base = scope.len();
                for p in params.iter() {
                    let domain = self.objects_of(&p.ty);
                    scope.push(VarInfo {
                        name: p.var.text.clone(),
                        domain,
                    });
                }
                let quantified: Vec<Arc<ObjectSet>> = scope[base..]
                    .iter()
                    .map(|v| Arc::clone(&v.domain))
                    .collect();
                let mut inner = Body::default();
                let satisfiable = self.conjunction(body, scope, &mut inner);
                scope.truncate(base);
                let satisfiable = satisfiable?;
                if quantified.iter().any(|d| d.list.is_empty()) {
                    return Ok(true);
                }
                if !satisfiable {
                    return Ok(false);
                }
                let count = quantified
                    .iter()
                    .try_fold(1usize, |acc, d| acc.checked_mul(d.list.len()))
                    .unwrap_or(usize::MAX);
                if count.saturating_mul(1 + inner.pos.len() + inner.neg.len()) > EXPANSION_LIMIT {
                    return Err(GroundError::TooManyInstances {
                        what: "the universal quantifier".to_string(),
                        limit: EXPANSION_LIMIT,
                        location: self.location(*span),
                    });
                }
                let mut assignment: Vec<u32> = vec![0; quantified.len()];
                Ok(expand_forall(
                    &inner,
                    base as u32,
                    &quantified,
                    0,
                    &mut assignment,
                    out,
                ))
            }
        }
    }

    /// Whether expanding `(forall (params) body)` would make too many axiom instances: a
    /// body that needs axioms of its own (a disjunction, an existential) gets one per
    /// assignment of `params`, each ranging over the objects of the body's other free
    /// variables. Expansion keeps the relaxation informed (the instances are positive
    /// preconditions), so it is kept wherever it is cheap; past
    /// [`FORALL_EXPANSION_LIMIT`] instances the quantifier becomes a negated derived atom.
    fn expansion_too_large(
        &mut self,
        params: &[Parameter],
        body: &Nnf<'_>,
        scope: &[VarInfo],
    ) -> bool {
        if is_conjunctive(body) {
            return false;
        }
        let mut names = HashSet::new();
        free_vars(body, &mut Vec::new(), &mut names);
        let mut count: usize = 1;
        for p in params {
            count = count.saturating_mul(self.objects_of(&p.ty).list.len());
        }
        for name in names {
            if params.iter().any(|p| p.var.as_str() == name) {
                continue;
            }
            if let Some(v) = scope.iter().rev().find(|v| v.name == name) {
                count = count.saturating_mul(v.domain.list.len());
            }
        }
        count > FORALL_EXPANSION_LIMIT
    }

    /// Whether `a`'s predicate is static: no action changes it and no rule derives it.
    fn is_static(&self, a: &Atom) -> bool {
        let name = a.predicate.as_str();
        !self.fluent_names.contains(name) && !self.derived_names.contains(name)
    }

    /// `(forall (params) body)` whose expansion is too large (see `expansion_too_large`),
    /// e.g. PDDLStream's `(forall (?b2 ?p2) (imply (AtPose ?b2 ?p2) (CFree ?b ?p
    /// ?b2 ?p2)))`, compiled as Fast Downward does, to the negation of a fresh derived atom
    /// `∃ params. ¬body`. Expanding it instead makes one disjunction axiom per assignment
    /// of the quantified variables, each enumerating its unbound variables over every
    /// object: |objects|⁴ bindings in that example.
    ///
    /// The static positive atoms of the enclosing conjunction (`context`) join the axiom's
    /// body: the derived atom is only ever read where they hold, and they bind its free
    /// variables to the instances that can matter instead of every object. Context atoms
    /// that mention a quantified variable's name are left out (the quantifier would capture
    /// them).
    fn negated_exists(
        &mut self,
        params: &[Parameter],
        body: &Nnf<'_>,
        span: Span,
        context: &[&Atom],
        scope: &[VarInfo],
        out: &mut Body,
    ) -> Result<bool, GroundError> {
        let quantified: Vec<&str> = params.iter().map(|p| p.var.as_str()).collect();
        let captured = |a: &Atom| {
            a.args
                .iter()
                .any(|t| matches!(t, Term::Variable(v) if quantified.contains(&v.as_str())))
        };
        let mut parts: Vec<Nnf<'_>> = context
            .iter()
            .filter(|a| !captured(a))
            .map(|&a| Nnf::Lit(true, a))
            .collect();
        parts.push(negate(body, span));
        let violation = Nnf::Exists(params, Box::new(Nnf::And(parts)), span);
        if let Some(atom) = self.fresh_atom(&violation, scope)? {
            out.neg.push(atom);
        }
        Ok(true)
    }

    /// Rule bodies equivalent to `f` (their disjunction) with the variables of `scope` plus
    /// any top-level existential variables.
    fn rule_bodies(
        &mut self,
        f: &Nnf<'_>,
        scope: &[VarInfo],
    ) -> Result<Vec<(Vec<VarInfo>, Body)>, GroundError> {
        match f {
            Nnf::Or(items, _) => {
                let mut all = Vec::new();
                for item in items {
                    all.extend(self.rule_bodies(item, scope)?);
                }
                Ok(all)
            }
            Nnf::Exists(params, body, _) => {
                let mut inner = scope.to_vec();
                for p in params.iter() {
                    let domain = self.objects_of(&p.ty);
                    inner.push(VarInfo {
                        name: p.var.text.clone(),
                        domain,
                    });
                }
                self.rule_bodies(body, &inner)
            }
            _ => {
                let mut vars = scope.to_vec();
                let mut body = Body::default();
                if self.conjunction(f, &mut vars, &mut body)? {
                    Ok(vec![(vars, body)])
                } else {
                    Ok(Vec::new())
                }
            }
        }
    }

    /// A fresh derived atom equivalent to the disjunction or existential `f`, with axioms
    /// defining it; `None` when `f` is statically false.
    fn fresh_atom(
        &mut self,
        f: &Nnf<'_>,
        scope: &[VarInfo],
    ) -> Result<Option<LiftedAtom>, GroundError> {
        let (kind, span) = match f {
            Nnf::Or(_, span) => ("or", *span),
            Nnf::Exists(_, _, span) => ("exists", *span),
            _ => ("sub", Span::default()),
        };
        let mut names = HashSet::new();
        free_vars(f, &mut Vec::new(), &mut names);
        let mut free: Vec<u32> = Vec::new();
        for name in &names {
            match scope.iter().rposition(|v| v.name == *name) {
                Some(i) => free.push(i as u32),
                None => {
                    return Err(GroundError::UnboundVariable {
                        name: (*name).to_string(),
                        location: self.location(span),
                    });
                }
            }
        }
        free.sort_unstable();
        let rule_scope: Vec<VarInfo> = free
            .iter()
            .filter_map(|&i| scope.get(i as usize).cloned())
            .collect();
        let bodies = self.rule_bodies(f, &rule_scope)?;
        if bodies.is_empty() {
            return Ok(None);
        }
        self.fresh_counter += 1;
        let name = format!("@{kind}{}", self.fresh_counter);
        let pred = self.preds.len() as u32;
        let file = match self.file {
            FileRef::Domain => Arc::clone(&self.domain_file),
            FileRef::Problem => Arc::clone(&self.problem_file),
        };
        self.preds.push(PredInfo {
            name: name.clone(),
            kind: PredKind::Derived,
            origin: Some((file, span)),
            owner: Some(self.owner.clone()),
        });
        self.pred_ids.insert(name, pred);
        let head = LiftedAtom {
            pred,
            args: (0..free.len() as u32).map(Arg::Var).collect(),
            span,
        };
        for (vars, body) in bodies {
            self.axioms.push(AxiomRule {
                head: head.clone(),
                vars,
                body,
            });
        }
        Ok(Some(LiftedAtom {
            pred,
            args: free.into_iter().map(Arg::Var).collect(),
            span,
        }))
    }

    /// Flattens `e` into `acc` (literals of the current context) and `all` (effects of
    /// nested `forall`/`when` contexts).
    #[allow(clippy::too_many_arguments)]
    fn flatten_effect(
        &mut self,
        e: &Effect,
        scope: &mut Vec<VarInfo>,
        nparams: usize,
        condition: &Body,
        nested: bool,
        acc: &mut LiftedEffect,
        all: &mut Vec<LiftedEffect>,
        cost: &mut Vec<CostTerm>,
    ) -> Result<(), GroundError> {
        match &e.kind {
            EffectKind::And(es) => {
                for x in es {
                    self.flatten_effect(x, scope, nparams, condition, nested, acc, all, cost)?;
                }
            }
            EffectKind::Add(a) | EffectKind::Delete(a) => {
                if self.derived_names.contains(a.predicate.as_str()) {
                    return Err(GroundError::DerivedInEffect {
                        predicate: a.predicate.text.clone(),
                        location: self.location(e.span),
                    });
                }
                let atom = self.atom(a, scope)?;
                if matches!(e.kind, EffectKind::Add(_)) {
                    acc.add.push(atom);
                } else {
                    acc.del.push(atom);
                }
            }
            EffectKind::Forall(params, inner) => {
                let base = scope.len();
                for p in params {
                    let domain = self.objects_of(&p.ty);
                    scope.push(VarInfo {
                        name: p.var.text.clone(),
                        domain,
                    });
                }
                let mut sub = LiftedEffect {
                    vars: scope
                        .get(nparams..)
                        .map(<[VarInfo]>::to_vec)
                        .unwrap_or_default(),
                    condition: condition.clone(),
                    ..LiftedEffect::default()
                };
                let result = self
                    .flatten_effect(inner, scope, nparams, condition, true, &mut sub, all, cost);
                scope.truncate(base);
                result?;
                all.push(sub);
            }
            EffectKind::When(c, inner) => {
                let mut cond = condition.clone();
                if !self.conjunction(&nnf(c, false), scope, &mut cond)? {
                    return Ok(());
                }
                let mut sub = LiftedEffect {
                    vars: scope
                        .get(nparams..)
                        .map(<[VarInfo]>::to_vec)
                        .unwrap_or_default(),
                    condition: cond.clone(),
                    ..LiftedEffect::default()
                };
                self.flatten_effect(inner, scope, nparams, &cond, true, &mut sub, all, cost)?;
                all.push(sub);
            }
            EffectKind::IncreaseCost(x) => {
                if nested {
                    return Err(GroundError::ConditionalCost {
                        location: self.location(e.span),
                    });
                }
                match x {
                    CostExpr::Number(v, _) => cost.push(CostTerm::Number(*v)),
                    CostExpr::Function(ft) => {
                        let mut args = Vec::with_capacity(ft.args.len());
                        for t in &ft.args {
                            args.push(self.term(t, scope)?);
                        }
                        cost.push(CostTerm::Function {
                            name: ft.name.text.clone(),
                            args,
                            span: ft.span,
                        });
                    }
                }
            }
        }
        Ok(())
    }
}

/// Appends every instance of `inner` with variables `base..` set to each assignment over
/// `domains`; false if some instance is statically false.
fn expand_forall(
    inner: &Body,
    base: u32,
    domains: &[Arc<ObjectSet>],
    depth: usize,
    assignment: &mut Vec<u32>,
    out: &mut Body,
) -> bool {
    if let Some(d) = domains.get(depth) {
        for &o in &d.list {
            if let Some(slot) = assignment.get_mut(depth) {
                *slot = o;
            }
            if !expand_forall(inner, base, domains, depth + 1, assignment, out) {
                return false;
            }
        }
        return true;
    }
    let subst = |a: Arg| match a {
        Arg::Var(v) if v >= base => assignment
            .get((v - base) as usize)
            .map_or(a, |&o| Arg::Obj(o)),
        _ => a,
    };
    let atom = |x: &LiftedAtom| LiftedAtom {
        pred: x.pred,
        args: x.args.iter().map(|&a| subst(a)).collect(),
        span: x.span,
    };
    for (a, b) in &inner.eq {
        match (subst(*a), subst(*b)) {
            (Arg::Obj(x), Arg::Obj(y)) if x != y => return false,
            (Arg::Obj(_), Arg::Obj(_)) => {}
            (x, y) if x == y => {}
            (x, y) => out.eq.push((x, y)),
        }
    }
    for (a, b) in &inner.neq {
        match (subst(*a), subst(*b)) {
            (x, y) if x == y => return false,
            (Arg::Obj(_), Arg::Obj(_)) => {}
            (x, y) => out.neq.push((x, y)),
        }
    }
    out.pos.extend(inner.pos.iter().map(atom));
    out.neg.extend(inner.neg.iter().map(atom));
    true
}
