//! The typed syntax tree of domain, problem and stream files.
//!
//! Every name carries its span so that later stages (grounding, stream cross-checks,
//! validation) can still point at the text. All names are lower-case: PDDL is
//! case-insensitive. Variables keep their leading `?`.

use std::sync::Arc;

use super::source::{SourceFile, Span};

/// A lower-cased identifier and where it was written.
#[derive(Clone, Debug, PartialEq, Eq, Hash)]
pub struct Name {
    /// Lower-case text; variables include the `?`.
    pub text: String,
    /// Where it was written.
    pub span: Span,
}

impl Name {
    /// A name with the given text and span.
    pub fn new(text: impl Into<String>, span: Span) -> Self {
        Name {
            text: text.into(),
            span,
        }
    }

    /// The text.
    pub fn as_str(&self) -> &str {
        &self.text
    }
}

/// A PDDL requirement flag (`:strips`, `:typing`, ...).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Requirement {
    /// `:strips`
    Strips,
    /// `:typing`
    Typing,
    /// `:negative-preconditions`
    NegativePreconditions,
    /// `:disjunctive-preconditions`
    DisjunctivePreconditions,
    /// `:equality`
    Equality,
    /// `:existential-preconditions`
    ExistentialPreconditions,
    /// `:universal-preconditions`
    UniversalPreconditions,
    /// `:quantified-preconditions` (existential + universal)
    QuantifiedPreconditions,
    /// `:conditional-effects`
    ConditionalEffects,
    /// `:adl` (strips, typing, negation, disjunction, equality, quantifiers, conditional effects)
    Adl,
    /// `:derived-predicates`
    DerivedPredicates,
    /// `:action-costs`
    ActionCosts,
}

impl Requirement {
    /// Every supported requirement with its keyword.
    pub const ALL: [(Requirement, &'static str); 12] = [
        (Requirement::Strips, ":strips"),
        (Requirement::Typing, ":typing"),
        (
            Requirement::NegativePreconditions,
            ":negative-preconditions",
        ),
        (
            Requirement::DisjunctivePreconditions,
            ":disjunctive-preconditions",
        ),
        (Requirement::Equality, ":equality"),
        (
            Requirement::ExistentialPreconditions,
            ":existential-preconditions",
        ),
        (
            Requirement::UniversalPreconditions,
            ":universal-preconditions",
        ),
        (
            Requirement::QuantifiedPreconditions,
            ":quantified-preconditions",
        ),
        (Requirement::ConditionalEffects, ":conditional-effects"),
        (Requirement::Adl, ":adl"),
        (Requirement::DerivedPredicates, ":derived-predicates"),
        (Requirement::ActionCosts, ":action-costs"),
    ];

    /// The requirement named by a keyword such as `:typing`, if supported.
    pub fn from_keyword(word: &str) -> Option<Requirement> {
        Self::ALL.iter().find(|(_, k)| *k == word).map(|(r, _)| *r)
    }

    /// The keyword, e.g. `:typing`.
    pub fn keyword(self) -> &'static str {
        Self::ALL
            .iter()
            .find(|(r, _)| *r == self)
            .map_or(":strips", |(_, k)| k)
    }
}

/// The type of a parameter, constant or object.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum TypeRef {
    /// No type given: the root type `object`.
    Object,
    /// A single named type.
    Named(Name),
    /// `(either t1 t2 ...)`.
    Either(Vec<Name>),
}

/// `?x - t` in a parameter list.
#[derive(Clone, Debug, PartialEq)]
pub struct Parameter {
    /// The variable, with its `?`.
    pub var: Name,
    /// Its type.
    pub ty: TypeRef,
}

/// A declared type and its parent (`block - object`).
#[derive(Clone, Debug, PartialEq)]
pub struct TypeDecl {
    /// The type's name.
    pub name: Name,
    /// Its parent type (`Object` when none is given).
    pub parent: TypeRef,
}

/// A constant (domain) or object (problem) and its type.
#[derive(Clone, Debug, PartialEq)]
pub struct ObjectDecl {
    /// The object's name.
    pub name: Name,
    /// Its type.
    pub ty: TypeRef,
}

/// A predicate declaration `(on ?x - block ?y - block)`.
#[derive(Clone, Debug, PartialEq)]
pub struct PredicateDecl {
    /// The predicate's name.
    pub name: Name,
    /// Its typed parameters.
    pub params: Vec<Parameter>,
    /// The whole declaration (for an implicit declaration: its first use, in `implicit_at`'s
    /// file).
    pub span: Span,
    /// `file:line:col` of the first use that declared it, for a predicate the domain does not
    /// declare but a stream file or problem uses (PDDLStream's habit); `None` when the domain
    /// declares it.
    pub implicit_at: Option<String>,
}

impl PredicateDecl {
    /// Where the declaration is, for notes: the domain position, or the first use.
    pub fn declared_at(&self, domain_file: &SourceFile) -> String {
        match &self.implicit_at {
            Some(at) => format!("{at} (declared implicitly by this use)"),
            None => format!(
                "{}:{}",
                domain_file.name(),
                domain_file.line_col(self.span.start)
            ),
        }
    }
}

/// A function declaration `(road-length ?a ?b - city)` (only cost functions are supported).
#[derive(Clone, Debug, PartialEq)]
pub struct FunctionDecl {
    /// The function's name (`total-cost` for the cost accumulator).
    pub name: Name,
    /// Its typed parameters.
    pub params: Vec<Parameter>,
    /// The whole declaration.
    pub span: Span,
}

/// An argument of an atom: a variable or a constant/object.
#[derive(Clone, Debug, PartialEq, Eq, Hash)]
pub enum Term {
    /// `?x`
    Variable(Name),
    /// A constant or object name.
    Constant(Name),
}

impl Term {
    /// The variable or constant name.
    pub fn name(&self) -> &Name {
        match self {
            Term::Variable(n) | Term::Constant(n) => n,
        }
    }
}

/// `(pred t1 ... tn)`.
#[derive(Clone, Debug, PartialEq)]
pub struct Atom {
    /// The predicate.
    pub predicate: Name,
    /// The arguments.
    pub args: Vec<Term>,
    /// The whole atom.
    pub span: Span,
}

/// A precondition, goal, derived-predicate body or effect condition.
#[derive(Clone, Debug, PartialEq)]
pub struct Condition {
    /// The formula.
    pub kind: ConditionKind,
    /// The whole formula.
    pub span: Span,
}

/// The shapes of a condition.
#[derive(Clone, Debug, PartialEq)]
pub enum ConditionKind {
    /// `(and)` or an omitted precondition.
    True,
    /// An atom.
    Atom(Atom),
    /// `(= t1 t2)`.
    Equal(Term, Term),
    /// `(not c)`.
    Not(Box<Condition>),
    /// `(and c1 ... cn)`.
    And(Vec<Condition>),
    /// `(or c1 ... cn)`.
    Or(Vec<Condition>),
    /// `(imply c1 c2)`.
    Imply(Box<Condition>, Box<Condition>),
    /// `(exists (params) c)`.
    Exists(Vec<Parameter>, Box<Condition>),
    /// `(forall (params) c)`.
    Forall(Vec<Parameter>, Box<Condition>),
}

/// A function application `(road-length ?a ?b)` in a cost expression or init value.
#[derive(Clone, Debug, PartialEq)]
pub struct FunctionTerm {
    /// The function.
    pub name: Name,
    /// The arguments.
    pub args: Vec<Term>,
    /// The whole application.
    pub span: Span,
}

/// The amount in `(increase (total-cost) X)`.
#[derive(Clone, Debug, PartialEq)]
pub enum CostExpr {
    /// A non-negative number.
    Number(f64, Span),
    /// A (static) function of the action's arguments.
    Function(FunctionTerm),
}

/// An action effect.
#[derive(Clone, Debug, PartialEq)]
pub struct Effect {
    /// The effect.
    pub kind: EffectKind,
    /// The whole effect.
    pub span: Span,
}

/// The shapes of an effect.
#[derive(Clone, Debug, PartialEq)]
pub enum EffectKind {
    /// `(and e1 ... en)` (also the empty effect).
    And(Vec<Effect>),
    /// An atom made true.
    Add(Atom),
    /// `(not atom)`: an atom made false.
    Delete(Atom),
    /// `(forall (params) e)`.
    Forall(Vec<Parameter>, Box<Effect>),
    /// `(when c e)`.
    When(Condition, Box<Effect>),
    /// `(increase (total-cost) X)`.
    IncreaseCost(CostExpr),
}

/// An action schema.
#[derive(Clone, Debug, PartialEq)]
pub struct Action {
    /// The action's name.
    pub name: Name,
    /// Its typed parameters.
    pub params: Vec<Parameter>,
    /// Its precondition (`True` when omitted).
    pub precondition: Condition,
    /// Its effect (empty `And` when omitted).
    pub effect: Effect,
    /// The whole `(:action ...)`.
    pub span: Span,
}

/// `(:derived (head ?x ...) body)`.
#[derive(Clone, Debug, PartialEq)]
pub struct DerivedPredicate {
    /// The derived predicate's name (declared in `:predicates`).
    pub predicate: Name,
    /// The head's variables, typed by the predicate declaration.
    pub params: Vec<Parameter>,
    /// The body.
    pub body: Condition,
    /// The whole `(:derived ...)`.
    pub span: Span,
}

/// A lowered domain file.
#[derive(Clone, Debug)]
pub struct Domain {
    /// The file it came from.
    pub file: Arc<SourceFile>,
    /// `(domain NAME)`.
    pub name: Name,
    /// Requirements, as declared (with their spans), expanded (`:adl` implies its parts).
    pub requirements: Vec<(Requirement, Span)>,
    /// Declared types (the root `object` is implicit).
    pub types: Vec<TypeDecl>,
    /// Domain constants.
    pub constants: Vec<ObjectDecl>,
    /// Declared predicates, derived ones included.
    pub predicates: Vec<PredicateDecl>,
    /// Declared functions (`total-cost` and static cost functions).
    pub functions: Vec<FunctionDecl>,
    /// Action schemas.
    pub actions: Vec<Action>,
    /// Derived predicate rules.
    pub derived: Vec<DerivedPredicate>,
    /// Names used as constants in the domain but not declared there: PDDL domains in the
    /// wild rely on the problem declaring them; they are checked when a problem is bound.
    pub undeclared_constants: Vec<Name>,
    /// Functions used in `(increase (total-cost) (f ...))` but not declared in `:functions`:
    /// PDDLStream domains leave them to the stream file's `(:function ...)`. Checked when a
    /// stream file or problem is bound.
    pub undeclared_functions: Vec<FunctionTerm>,
}

/// A numeric initial value `(= (f a b) 5)`.
#[derive(Clone, Debug, PartialEq)]
pub struct InitValue {
    /// The function application (arguments are objects).
    pub function: FunctionTerm,
    /// The value.
    pub value: f64,
    /// The whole `(= ...)`.
    pub span: Span,
}

/// The optimisation metric.
#[derive(Clone, Debug, PartialEq)]
pub enum Metric {
    /// `(:metric minimize (total-cost))`.
    MinimizeTotalCost(Span),
}

/// A lowered problem file.
#[derive(Clone, Debug)]
pub struct Problem {
    /// The file it came from.
    pub file: Arc<SourceFile>,
    /// `(problem NAME)`.
    pub name: Name,
    /// `(:domain NAME)`.
    pub domain_name: Name,
    /// Problem-level requirements.
    pub requirements: Vec<(Requirement, Span)>,
    /// Declared objects.
    pub objects: Vec<ObjectDecl>,
    /// Initial atoms (ground).
    pub init: Vec<Atom>,
    /// Initial numeric values.
    pub init_values: Vec<InitValue>,
    /// The goal (may be `True`).
    pub goal: Condition,
    /// The metric, if any.
    pub metric: Option<Metric>,
}

/// `(:stream NAME :inputs ... :domain ... :outputs ... :certified ...)`.
#[derive(Clone, Debug, PartialEq)]
pub struct StreamDecl {
    /// The stream's name.
    pub name: Name,
    /// Input variables.
    pub inputs: Vec<Name>,
    /// Facts the inputs must satisfy (a conjunction of atoms).
    pub domain: Vec<Atom>,
    /// Fluent predicates the stream may read (`:fluents`).
    pub fluents: Vec<Name>,
    /// Output variables.
    pub outputs: Vec<Name>,
    /// Facts certified about inputs and outputs (a conjunction of atoms).
    pub certified: Vec<Atom>,
    /// The whole declaration.
    pub span: Span,
}

/// `(:function (F ?a ...) (and ...))`: a cost function computed by a stream.
#[derive(Clone, Debug, PartialEq)]
pub struct StreamFunction {
    /// The function and its parameters as variables.
    pub head: FunctionTerm,
    /// Facts its arguments must satisfy.
    pub domain: Vec<Atom>,
    /// The whole declaration.
    pub span: Span,
}

/// `(:predicate (P ?a ...) (and ...))`: a test evaluated by a stream.
#[derive(Clone, Debug, PartialEq)]
pub struct StreamPredicate {
    /// The predicate and its parameters as variables.
    pub head: Atom,
    /// Facts its arguments must satisfy.
    pub domain: Vec<Atom>,
    /// The whole declaration.
    pub span: Span,
}

/// `(:rule :inputs ... :domain ... :certified ...)`: a logical consequence, no computation.
#[derive(Clone, Debug, PartialEq)]
pub struct Rule {
    /// Input variables.
    pub inputs: Vec<Name>,
    /// Premises.
    pub domain: Vec<Atom>,
    /// Consequences.
    pub certified: Vec<Atom>,
    /// The whole declaration.
    pub span: Span,
}

/// A lowered stream file.
#[derive(Clone, Debug)]
pub struct StreamFile {
    /// The file it came from.
    pub file: Arc<SourceFile>,
    /// `(stream NAME)`.
    pub name: Name,
    /// Streams.
    pub streams: Vec<StreamDecl>,
    /// Cost functions.
    pub functions: Vec<StreamFunction>,
    /// Test predicates.
    pub predicates: Vec<StreamPredicate>,
    /// Rules.
    pub rules: Vec<Rule>,
}
