//! A row group's values, column by column, as the low-level column writer takes them.
//!
//! The arrow-rs `parquet` crate can write through Arrow arrays, but that brings the whole
//! `arrow` tree into the build for two tables of a dozen fixed columns. Its column writer API
//! takes what these buffers hold: a column's values, and for nullable and list columns the
//! Dremel definition and repetition levels. Each buffer also gives its schema node, so the
//! schema and the values cannot disagree on a column's type.

use std::sync::Arc;

use parquet::basic::{LogicalType, Repetition, Type as PhysicalType};
use parquet::data_type::{
    BoolType, ByteArray, ByteArrayType, DataType, DoubleType, Int32Type, Int64Type,
};
use parquet::errors::Result;
use parquet::file::writer::SerializedColumnWriter;
use parquet::schema::types::{ColumnPath, Type, TypePtr};

/// A Rust value type with its Parquet physical (and logical) type.
pub(crate) trait Leaf: Sized {
    /// The parquet crate's type of the column writer.
    type Physical: DataType<T = Self>;
    /// The leaf node named `name`.
    fn node(name: &str, repetition: Repetition) -> Result<Type>;
}

fn primitive(name: &str, physical: PhysicalType, repetition: Repetition) -> Result<Type> {
    Type::primitive_type_builder(name, physical)
        .with_repetition(repetition)
        .build()
}

impl Leaf for f64 {
    type Physical = DoubleType;
    fn node(name: &str, repetition: Repetition) -> Result<Type> {
        primitive(name, PhysicalType::DOUBLE, repetition)
    }
}

impl Leaf for i64 {
    type Physical = Int64Type;
    fn node(name: &str, repetition: Repetition) -> Result<Type> {
        primitive(name, PhysicalType::INT64, repetition)
    }
}

impl Leaf for i32 {
    type Physical = Int32Type;
    fn node(name: &str, repetition: Repetition) -> Result<Type> {
        primitive(name, PhysicalType::INT32, repetition)
    }
}

impl Leaf for bool {
    type Physical = BoolType;
    fn node(name: &str, repetition: Repetition) -> Result<Type> {
        primitive(name, PhysicalType::BOOLEAN, repetition)
    }
}

/// Text: a byte array annotated as UTF-8, so that readers give strings, not bytes.
impl Leaf for ByteArray {
    type Physical = ByteArrayType;
    fn node(name: &str, repetition: Repetition) -> Result<Type> {
        Type::primitive_type_builder(name, PhysicalType::BYTE_ARRAY)
            .with_repetition(repetition)
            .with_logical_type(Some(LogicalType::String))
            .build()
    }
}

/// How a column's pages are encoded.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Encoding {
    /// A dictionary page and indices: for columns of few distinct values (a status, a regime,
    /// a swept parameter's grid values, a worker's name), where it shrinks the column to a
    /// few bits a row.
    Dictionary,
    /// Plain values: for the computed floats, nearly all distinct, where a dictionary would
    /// be built only to be given up.
    Plain,
}

/// One column of a row group being filled.
pub(crate) trait ColumnData {
    /// The schema node of the column called `name`.
    fn node(&self, name: &str) -> Result<TypePtr>;
    /// The path of the column's leaf (what writer properties are keyed by).
    fn path(&self, name: &str) -> ColumnPath;
    /// The column's encoding.
    fn encoding(&self) -> Encoding;
    /// Writes the buffered values into the row group's column and empties the buffer.
    fn write_into(&mut self, column: &mut SerializedColumnWriter<'_>) -> Result<()>;
}

/// A column with a value in every row.
pub(crate) struct Required<T> {
    values: Vec<T>,
    encoding: Encoding,
}

impl<T> Required<T> {
    pub(crate) fn new(encoding: Encoding) -> Self {
        Required {
            values: Vec::new(),
            encoding,
        }
    }

    pub(crate) fn push(&mut self, v: T) {
        self.values.push(v);
    }
}

impl<T: Leaf> ColumnData for Required<T> {
    fn node(&self, name: &str) -> Result<TypePtr> {
        T::node(name, Repetition::REQUIRED).map(Arc::new)
    }
    fn path(&self, name: &str) -> ColumnPath {
        ColumnPath::from(name)
    }
    fn encoding(&self) -> Encoding {
        self.encoding
    }
    fn write_into(&mut self, column: &mut SerializedColumnWriter<'_>) -> Result<()> {
        column
            .typed::<T::Physical>()
            .write_batch(&self.values, None, None)?;
        self.values.clear();
        Ok(())
    }
}

/// A column whose rows may be null (where the point object has null): definition level 1 for
/// a value, 0 for a null, and only the values themselves in `values`.
pub(crate) struct Optional<T> {
    values: Vec<T>,
    def: Vec<i16>,
    encoding: Encoding,
}

impl<T> Optional<T> {
    pub(crate) fn new(encoding: Encoding) -> Self {
        Optional {
            values: Vec::new(),
            def: Vec::new(),
            encoding,
        }
    }

    pub(crate) fn push(&mut self, v: Option<T>) {
        match v {
            Some(v) => {
                self.values.push(v);
                self.def.push(1);
            }
            None => self.def.push(0),
        }
    }
}

impl<T: Leaf> ColumnData for Optional<T> {
    fn node(&self, name: &str) -> Result<TypePtr> {
        T::node(name, Repetition::OPTIONAL).map(Arc::new)
    }
    fn path(&self, name: &str) -> ColumnPath {
        ColumnPath::from(name)
    }
    fn encoding(&self) -> Encoding {
        self.encoding
    }
    fn write_into(&mut self, column: &mut SerializedColumnWriter<'_>) -> Result<()> {
        column
            .typed::<T::Physical>()
            .write_batch(&self.values, Some(&self.def), None)?;
        self.values.clear();
        self.def.clear();
        Ok(())
    }
}

/// The element's name in the standard three-level list (the LIST logical type of the Parquet
/// format's specification, in the apache/parquet-format repository):
/// `required group NAME (LIST) { repeated group list { required T element; } }`.
const LIST: &str = "list";
const ELEMENT: &str = "element";

/// A column holding a list of values in every row (a point's Poincare samples; a failed
/// point's list is empty, as its JSON arrays are, not null). Each element has definition level
/// 1 and repetition level 0 if it starts its row's list, 1 if it continues it; an empty list
/// is one level pair (0, 0) with no value.
pub(crate) struct List<T> {
    values: Vec<T>,
    def: Vec<i16>,
    rep: Vec<i16>,
    encoding: Encoding,
}

impl<T: Copy> List<T> {
    pub(crate) fn new(encoding: Encoding) -> Self {
        List {
            values: Vec::new(),
            def: Vec::new(),
            rep: Vec::new(),
            encoding,
        }
    }

    pub(crate) fn push(&mut self, row: &[T]) {
        if row.is_empty() {
            self.def.push(0);
            self.rep.push(0);
            return;
        }
        self.values.extend_from_slice(row);
        self.def.extend(std::iter::repeat_n(1, row.len()));
        self.rep.push(0);
        self.rep.extend(std::iter::repeat_n(1, row.len() - 1));
    }

    /// The elements buffered (what bounds a row group's memory).
    pub(crate) fn elements(&self) -> usize {
        self.values.len()
    }
}

impl<T: Leaf + Copy> ColumnData for List<T> {
    fn node(&self, name: &str) -> Result<TypePtr> {
        let element = T::node(ELEMENT, Repetition::REQUIRED)?;
        let list = Type::group_type_builder(LIST)
            .with_repetition(Repetition::REPEATED)
            .with_fields(vec![Arc::new(element)])
            .build()?;
        Type::group_type_builder(name)
            .with_repetition(Repetition::REQUIRED)
            .with_logical_type(Some(LogicalType::List))
            .with_fields(vec![Arc::new(list)])
            .build()
            .map(Arc::new)
    }
    fn path(&self, name: &str) -> ColumnPath {
        ColumnPath::new(vec![name.to_owned(), LIST.to_owned(), ELEMENT.to_owned()])
    }
    fn encoding(&self) -> Encoding {
        self.encoding
    }
    fn write_into(&mut self, column: &mut SerializedColumnWriter<'_>) -> Result<()> {
        column.typed::<T::Physical>().write_batch(
            &self.values,
            Some(&self.def),
            Some(&self.rep),
        )?;
        self.values.clear();
        self.def.clear();
        self.rep.clear();
        Ok(())
    }
}
