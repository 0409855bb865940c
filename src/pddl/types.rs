//! The type hierarchy of a domain and the typed objects of a bound domain + problem.
//!
//! `object` is the implicit root. A type declared with an `(either a b)` parent is a subtype
//! of each of `a` and `b`. An object declared with an `(either a b)` type belongs to both.
//! Cycles in the hierarchy (reported by domain lowering) cannot make these queries loop.

use hashbrown::{HashMap, HashSet};

use super::ast::{Domain, Problem, TypeRef};

/// The name of the root type.
pub const OBJECT: &str = "object";

/// The declared types of a domain and their subtype relation.
#[derive(Clone, Debug, Default)]
pub struct TypeTable {
    /// Every type in declaration order, `object` first, each once.
    order: Vec<String>,
    /// For each type, itself and all its ancestors (always including `object`).
    ancestors: HashMap<String, HashSet<String>>,
}

impl TypeTable {
    /// Builds the hierarchy of `domain`'s `(:types ...)`.
    ///
    /// Parents that are not declared themselves are treated as children of `object` (domain
    /// lowering reports them). A type declared twice gets the union of its parents.
    pub fn new(domain: &Domain) -> TypeTable {
        let mut order = vec![OBJECT.to_string()];
        let mut parents: HashMap<String, Vec<String>> = HashMap::new();
        let mut seen: HashSet<String> = HashSet::from([OBJECT.to_string()]);
        let mut note = |name: &str, order: &mut Vec<String>| {
            if seen.insert(name.to_string()) {
                order.push(name.to_string());
            }
        };
        for decl in &domain.types {
            note(decl.name.as_str(), &mut order);
            let entry = parents.entry(decl.name.text.clone()).or_default();
            for parent in type_names(&decl.parent) {
                entry.push(parent.to_string());
            }
        }
        for decl in &domain.types {
            for parent in type_names(&decl.parent) {
                note(parent, &mut order);
            }
        }
        let ancestors = order
            .iter()
            .map(|ty| (ty.clone(), closure(ty, &parents)))
            .collect();
        TypeTable { order, ancestors }
    }

    /// True if `sub` is `sup` or a (transitive) subtype of it. Every type, declared or not, is
    /// a subtype of `object`.
    pub fn is_subtype(&self, sub: &str, sup: &str) -> bool {
        if sub == sup || sup == OBJECT {
            return true;
        }
        self.ancestors
            .get(sub)
            .is_some_and(|ancestors| ancestors.contains(sup))
    }

    /// True if every type `sub` stands for is a subtype of some type `sup` stands for.
    ///
    /// `(either a b)` as `sub` needs both `a` and `b` to fit; as `sup` it accepts either.
    pub fn is_subtype_ref(&self, sub: &TypeRef, sup: &TypeRef) -> bool {
        let sups = type_names(sup);
        type_names(sub)
            .into_iter()
            .all(|s| sups.iter().any(|t| self.is_subtype(s, t)))
    }

    /// True if some object could be of both types: one is a subtype of the other (for some
    /// members of `either`s). Used to reject only arguments that can never match.
    pub fn overlaps(&self, a: &TypeRef, b: &TypeRef) -> bool {
        let bs = type_names(b);
        type_names(a).into_iter().any(|x| {
            bs.iter()
                .any(|y| self.is_subtype(x, y) || self.is_subtype(y, x))
        })
    }

    /// True if `name` is `object` or a declared type (or a parent mentioned in `:types`).
    pub fn contains(&self, name: &str) -> bool {
        self.ancestors.contains_key(name)
    }

    /// Every type, `object` first, then in declaration order.
    pub fn types(&self) -> impl Iterator<Item = &str> {
        self.order.iter().map(String::as_str)
    }

    /// `ty` and all its ancestors (in no particular order); just `ty` and `object` when
    /// `ty` is not declared.
    pub fn ancestors_of<'a>(&'a self, ty: &'a str) -> Vec<&'a str> {
        match self.ancestors.get(ty) {
            Some(set) => set.iter().map(String::as_str).collect(),
            None if ty == OBJECT => vec![OBJECT],
            None => vec![ty, OBJECT],
        }
    }
}

/// The type names a [`TypeRef`] stands for (`object` for [`TypeRef::Object`]).
pub fn type_names(ty: &TypeRef) -> Vec<&str> {
    match ty {
        TypeRef::Object => vec![OBJECT],
        TypeRef::Named(n) => vec![n.as_str()],
        TypeRef::Either(ns) => ns.iter().map(|n| n.as_str()).collect(),
    }
}

/// `ty`, its ancestors and `object`, by a visited-set walk (terminates on cycles).
fn closure(ty: &str, parents: &HashMap<String, Vec<String>>) -> HashSet<String> {
    let mut out = HashSet::from([ty.to_string(), OBJECT.to_string()]);
    let mut stack = vec![ty];
    while let Some(t) = stack.pop() {
        for p in parents.get(t).into_iter().flatten() {
            if out.insert(p.clone()) {
                stack.push(p);
            }
        }
    }
    out
}

/// The objects of a domain bound to a problem: domain constants, then problem objects.
#[derive(Clone, Debug)]
pub struct Universe {
    types: TypeTable,
    objects: Vec<String>,
    declared: Vec<TypeRef>,
    index: HashMap<String, usize>,
    /// For each type name, the indices of its objects in declaration order.
    by_type: HashMap<String, Vec<usize>>,
}

impl Universe {
    /// Collects the constants of `domain` and objects of `problem`. An object declared twice
    /// (as a constant and an object, or twice in one list) keeps its first declaration.
    pub fn new(domain: &Domain, problem: &Problem) -> Universe {
        let types = TypeTable::new(domain);
        let mut objects = Vec::new();
        let mut declared = Vec::new();
        let mut index = HashMap::new();
        let mut by_type: HashMap<String, Vec<usize>> = HashMap::new();
        for decl in domain.constants.iter().chain(&problem.objects) {
            if index.contains_key(decl.name.as_str()) {
                continue;
            }
            let i = objects.len();
            index.insert(decl.name.text.clone(), i);
            objects.push(decl.name.text.clone());
            declared.push(decl.ty.clone());
            let mut memberships: HashSet<&str> = HashSet::new();
            for ty in type_names(&decl.ty) {
                memberships.extend(types.ancestors_of(ty));
            }
            for ty in memberships {
                by_type.entry(ty.to_string()).or_default().push(i);
            }
        }
        Universe {
            types,
            objects,
            declared,
            index,
            by_type,
        }
    }

    /// The type hierarchy of the domain.
    pub fn type_table(&self) -> &TypeTable {
        &self.types
    }

    /// All objects: domain constants then problem objects, in declaration order, each once.
    pub fn objects(&self) -> &[String] {
        &self.objects
    }

    /// The objects of type `ty` (subtypes included) in declaration order; for `either`, the
    /// union of its members' objects.
    pub fn objects_of(&self, ty: &TypeRef) -> Vec<&str> {
        let mut indices: Vec<usize> = Vec::new();
        for name in type_names(ty) {
            if let Some(list) = self.by_type.get(name) {
                indices.extend(list);
            }
        }
        if matches!(ty, TypeRef::Either(v) if v.len() > 1) {
            indices.sort_unstable();
            indices.dedup();
        }
        indices
            .into_iter()
            .filter_map(|i| self.objects.get(i).map(String::as_str))
            .collect()
    }

    /// The declared type of `object`, if it is declared.
    pub fn type_of(&self, object: &str) -> Option<&TypeRef> {
        self.index.get(object).and_then(|&i| self.declared.get(i))
    }

    /// True if `object` is declared and belongs to `ty` (a subtype of it, or for an object
    /// declared `(either a b)`, a subtype through `a` or `b`).
    pub fn is_of_type(&self, object: &str, ty: &TypeRef) -> bool {
        let Some(decl) = self.type_of(object) else {
            return false;
        };
        let wanted = type_names(ty);
        type_names(decl)
            .into_iter()
            .any(|d| wanted.iter().any(|w| self.types.is_subtype(d, w)))
    }

    /// True if `object` is a domain constant or problem object.
    pub fn contains(&self, object: &str) -> bool {
        self.index.contains_key(object)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::pddl::ast::{Name, ObjectDecl, TypeDecl};
    use crate::pddl::source::{SourceFile, Span};

    fn name(s: &str) -> Name {
        Name::new(s, Span::default())
    }

    fn named(s: &str) -> TypeRef {
        TypeRef::Named(name(s))
    }

    fn either(v: &[&str]) -> TypeRef {
        TypeRef::Either(v.iter().map(|s| name(s)).collect())
    }

    fn domain(types: &[(&str, TypeRef)], constants: &[(&str, TypeRef)]) -> Domain {
        Domain {
            file: SourceFile::new("d.pddl", ""),
            name: name("d"),
            requirements: Vec::new(),
            types: types
                .iter()
                .map(|(n, p)| TypeDecl {
                    name: name(n),
                    parent: p.clone(),
                })
                .collect(),
            constants: constants
                .iter()
                .map(|(n, t)| ObjectDecl {
                    name: name(n),
                    ty: t.clone(),
                })
                .collect(),
            predicates: Vec::new(),
            functions: Vec::new(),
            actions: Vec::new(),
            derived: Vec::new(),
            undeclared_constants: Vec::new(),
            undeclared_functions: Vec::new(),
        }
    }

    fn problem(objects: &[(&str, TypeRef)]) -> Problem {
        Problem {
            file: SourceFile::new("p.pddl", ""),
            name: name("p"),
            domain_name: name("d"),
            requirements: Vec::new(),
            objects: objects
                .iter()
                .map(|(n, t)| ObjectDecl {
                    name: name(n),
                    ty: t.clone(),
                })
                .collect(),
            init: Vec::new(),
            init_values: Vec::new(),
            goal: crate::pddl::ast::Condition {
                kind: crate::pddl::ast::ConditionKind::True,
                span: Span::default(),
            },
            metric: None,
        }
    }

    #[test]
    fn subtype_is_reflexive_transitive_and_rooted_at_object() {
        let d = domain(
            &[
                ("vehicle", TypeRef::Object),
                ("truck", named("vehicle")),
                ("place", TypeRef::Object),
            ],
            &[],
        );
        let t = TypeTable::new(&d);
        assert!(t.is_subtype("truck", "truck"));
        assert!(t.is_subtype("truck", "vehicle"));
        assert!(t.is_subtype("truck", "object"));
        assert!(!t.is_subtype("vehicle", "truck"));
        assert!(!t.is_subtype("truck", "place"));
        assert_eq!(
            t.types().collect::<Vec<_>>(),
            ["object", "vehicle", "truck", "place"]
        );
    }

    #[test]
    fn either_parent_makes_a_subtype_of_each() {
        let d = domain(
            &[
                ("a", TypeRef::Object),
                ("b", TypeRef::Object),
                ("c", either(&["a", "b"])),
            ],
            &[],
        );
        let t = TypeTable::new(&d);
        assert!(t.is_subtype("c", "a") && t.is_subtype("c", "b"));
        assert!(!t.is_subtype("a", "b"));
        assert!(t.is_subtype_ref(&named("c"), &either(&["a", "x"])));
        assert!(!t.is_subtype_ref(&either(&["a", "b"]), &named("a")));
        assert!(t.overlaps(&named("a"), &named("c")));
        assert!(!t.overlaps(&named("a"), &named("b")));
    }

    #[test]
    fn cycles_and_unknown_parents_do_not_loop() {
        let d = domain(
            &[("a", named("b")), ("b", named("a")), ("c", named("ghost"))],
            &[],
        );
        let t = TypeTable::new(&d);
        assert!(t.is_subtype("a", "b") && t.is_subtype("b", "a"));
        assert!(t.is_subtype("c", "ghost"));
        assert!(t.is_subtype("ghost", "object"));
        assert!(t.contains("ghost"));
    }

    #[test]
    fn universe_orders_constants_first_and_keeps_first_declaration() {
        let d = domain(
            &[("block", TypeRef::Object), ("table", TypeRef::Object)],
            &[("t1", named("table"))],
        );
        let p = problem(&[
            ("b1", named("block")),
            ("t1", named("block")),
            ("b2", named("block")),
            ("x", either(&["block", "table"])),
        ]);
        let u = Universe::new(&d, &p);
        assert_eq!(u.objects(), ["t1", "b1", "b2", "x"]);
        assert_eq!(u.type_of("t1"), Some(&named("table")));
        assert_eq!(u.objects_of(&named("block")), ["b1", "b2", "x"]);
        assert_eq!(u.objects_of(&named("table")), ["t1", "x"]);
        assert_eq!(u.objects_of(&TypeRef::Object), ["t1", "b1", "b2", "x"]);
        assert_eq!(
            u.objects_of(&either(&["table", "block"])),
            ["t1", "b1", "b2", "x"]
        );
        assert!(u.is_of_type("x", &named("table")) && u.is_of_type("x", &named("block")));
        assert!(!u.is_of_type("b1", &named("table")));
        assert!(!u.is_of_type("nope", &TypeRef::Object));
    }
}
