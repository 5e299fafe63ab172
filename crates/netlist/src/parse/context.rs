//! What the seeds share while `ron` reads one file: the registry, the error a visitor raised
//! (`Pending`, with the second place it points at, `Anchor`), and the outline's hints on how the
//! file is written, handed over in file order (`Feed`), in batches from the outline's thread when
//! the file is large (`Batches`). Each component and each parameter value takes the next hint, in file
//! order; past the end of a feed, it is read as without hints.

use std::borrow::Cow;
use std::cell::RefCell;
use std::fmt;

use kirchhoff_model::units::Dimension;
use kirchhoff_model::{ComponentType, Registry};
use rustc_hash::FxHashMap;
use serde::de::{self, Deserializer, Visitor};

use crate::tokens::ValueKind;

/// A semantic error raised inside a visitor; ron adds the position.
pub(super) struct Pending {
    pub(super) code: &'static str,
    pub(super) message: String,
    pub(super) help: Option<String>,
    /// Where to point besides the position ron reports.
    pub(super) anchor: Anchor,
}

/// A second place in the file an error points at.
pub(super) enum Anchor {
    /// Nothing more.
    None,
    /// The first definition of component `name` (for a duplicate).
    FirstDefinition(String),
    /// The type name of component `name`, instead of ron's position (a missing parameter is
    /// noticed at the closing parenthesis).
    TypeOf(String),
    /// The value of simulation setting `key`, instead of ron's position (a condition between
    /// settings is checked at the end of the block), and those of the settings `with` it.
    Setting { key: &'static str, with: &'static [&'static str] },
}

/// A struct field name: ron hands field names to `deserialize_identifier` only. Borrowed from the
/// text when the reader can lend it (the fast reader always does), so that reading a field name
/// allocates nothing.
pub(super) struct Key<'de>(pub(super) Cow<'de, str>);

impl<'de> serde::Deserialize<'de> for Key<'de> {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Key<'de>, D::Error> {
        struct V;
        impl<'de> Visitor<'de> for V {
            type Value = Key<'de>;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str("a field name")
            }
            fn visit_borrowed_str<E: de::Error>(self, s: &'de str) -> Result<Key<'de>, E> {
                Ok(Key(Cow::Borrowed(s)))
            }
            fn visit_str<E: de::Error>(self, s: &str) -> Result<Key<'de>, E> {
                Ok(Key(Cow::Owned(s.to_string())))
            }
        }
        d.deserialize_identifier(V)
    }
}

/// What every seed of one parse shares.
pub(super) struct Ctx {
    pub(super) registry: Registry,
    /// The registry's types by name (the first of a name, as a search of the registry finds).
    pub(super) types: FxHashMap<&'static str, &'static ComponentType>,
    pub(super) pending: RefCell<Option<Pending>>,
    /// For each component in file order: is its type followed by `(`? (`Ground` or `Ground()`.)
    pub(super) parens: RefCell<Option<Feed<bool>>>,
    /// For each component parameter in file order: how its value is written, so that a number
    /// is read as a number directly (`deserialize_any` makes `ron` try an identifier first and
    /// allocate an error for every number). `None`: no hints, every value read as any.
    pub(super) values: RefCell<Option<Feed<ValueKind>>>,
    /// Dimensions of the values of the parameter being read, when its unit is `"any"` (`None`:
    /// a bare number); taken by the component's parameter map after each value.
    pub(super) dims: RefCell<Vec<Option<Dimension>>>,
}

impl Ctx {
    pub(super) fn new(registry: Registry, parens: Feed<bool>, values: Option<Feed<ValueKind>>) -> Self {
        let mut types = FxHashMap::with_capacity_and_hasher(registry.len(), Default::default());
        for &t in registry {
            types.entry(t.name).or_insert(t);
        }
        Ctx {
            registry,
            types,
            pending: RefCell::new(None),
            parens: RefCell::new(Some(parens)),
            values: RefCell::new(values),
            dims: RefCell::new(Vec::new()),
        }
    }
    pub(super) fn fail<E: de::Error>(&self, code: &'static str, message: String, help: Option<String>) -> E {
        let e = E::custom(&message);
        *self.pending.borrow_mut() = Some(Pending { code, message, help, anchor: Anchor::None });
        e
    }
    /// Like [`Ctx::fail`], with a second place to point at.
    pub(super) fn fail_at<E: de::Error>(
        &self,
        code: &'static str,
        message: String,
        help: Option<String>,
        anchor: Anchor,
    ) -> E {
        let e: E = self.fail(code, message, help);
        if let Some(p) = self.pending.borrow_mut().as_mut() {
            p.anchor = anchor;
        }
        e
    }
}

/// Hints handed from the outline to the parser at a time.
const BATCH: usize = 4096;

/// Hints sent to the parser [`BATCH`] at a time, the rest when dropped. A send fails only when
/// the parser has stopped (an error): the outline goes on regardless.
pub(super) struct Batches<T> {
    buf: Vec<T>,
    tx: std::sync::mpsc::Sender<Vec<T>>,
}

impl<T> Batches<T> {
    pub(super) fn new(tx: std::sync::mpsc::Sender<Vec<T>>) -> Self {
        Batches { buf: Vec::with_capacity(BATCH), tx }
    }
    pub(super) fn push(&mut self, x: T) {
        self.buf.push(x);
        if self.buf.len() == BATCH {
            let _ = self.tx.send(std::mem::replace(&mut self.buf, Vec::with_capacity(BATCH)));
        }
    }
}

impl<T> Drop for Batches<T> {
    fn drop(&mut self) {
        let _ = self.tx.send(std::mem::take(&mut self.buf));
    }
}

/// Hints in file order: all known, or handed over in batches by the outline's thread.
pub(super) struct Feed<T> {
    items: std::vec::IntoIter<T>,
    more: Option<std::sync::mpsc::Receiver<Vec<T>>>,
}

impl<T> Feed<T> {
    pub(super) fn of(items: Vec<T>) -> Self {
        Feed { items: items.into_iter(), more: None }
    }
    pub(super) fn from_channel(rx: std::sync::mpsc::Receiver<Vec<T>>) -> Self {
        Feed { items: Vec::new().into_iter(), more: Some(rx) }
    }
    /// The next hint, waiting for the outline if it has not got there yet; `None` past the end.
    /// Inline: it is called for every component and every parameter value, by the seeds of the
    /// other modules.
    #[inline]
    pub(super) fn next(&mut self) -> Option<T> {
        loop {
            if let Some(x) = self.items.next() {
                return Some(x);
            }
            let batch = self.more.as_ref()?.recv().ok()?;
            self.items = batch.into_iter();
        }
    }
}
