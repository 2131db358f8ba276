//! Parameter lists of pbrt-v4 directives: `"type name" value` or `"type name" [ values ]`.
//!
//! Types, aliases and value rules follow the "Parameter Lists" section of the
//! pbrt-v4 input file format (<https://pbrt.org/fileformat-v4>). Values are
//! checked against the declared type while parsing, so consumers only see
//! well-formed lists; the typed getters of [`ParamSet`] then check that a
//! parameter has the type the consumer expects and record which parameters
//! were used, so that misspelt or unsupported ones can be reported.

use std::cell::Cell;
use std::fmt;

use super::lexer::{Token, TokenKind, Tokens};
use crate::scene::error::{Loc, SceneError, SceneResult};

/// Declared type of a parameter.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum ParamType {
    /// `integer`
    Integer,
    /// `float`
    Float,
    /// `point2`
    Point2,
    /// `vector2`
    Vector2,
    /// `point3` (alias `point`)
    Point3,
    /// `vector3` (alias `vector`)
    Vector3,
    /// `normal3` (alias `normal`)
    Normal3,
    /// `bool`
    Bool,
    /// `string`
    String,
    /// `texture`: the name of a texture defined with `Texture`.
    Texture,
    /// `rgb` (alias `color`)
    Rgb,
    /// `spectrum`: (wavelength, value) pairs, or a named spectrum or file name.
    Spectrum,
    /// `blackbody`: a temperature in Kelvin.
    Blackbody,
}

impl ParamType {
    /// Parses a pbrt-v4 type name, including the pbrt-v3 aliases.
    pub fn from_pbrt(s: &str) -> Option<ParamType> {
        Some(match s {
            "integer" => ParamType::Integer,
            "float" => ParamType::Float,
            "point2" => ParamType::Point2,
            "vector2" => ParamType::Vector2,
            "point3" | "point" => ParamType::Point3,
            "vector3" | "vector" => ParamType::Vector3,
            "normal3" | "normal" => ParamType::Normal3,
            "bool" => ParamType::Bool,
            "string" => ParamType::String,
            "texture" => ParamType::Texture,
            "rgb" | "color" => ParamType::Rgb,
            "spectrum" => ParamType::Spectrum,
            "blackbody" => ParamType::Blackbody,
            _ => return None,
        })
    }

    /// The canonical pbrt-v4 name.
    pub fn name(self) -> &'static str {
        match self {
            ParamType::Integer => "integer",
            ParamType::Float => "float",
            ParamType::Point2 => "point2",
            ParamType::Vector2 => "vector2",
            ParamType::Point3 => "point3",
            ParamType::Vector3 => "vector3",
            ParamType::Normal3 => "normal3",
            ParamType::Bool => "bool",
            ParamType::String => "string",
            ParamType::Texture => "texture",
            ParamType::Rgb => "rgb",
            ParamType::Spectrum => "spectrum",
            ParamType::Blackbody => "blackbody",
        }
    }

    /// Numbers per element for tuple types.
    fn arity(self) -> usize {
        match self {
            ParamType::Point2 | ParamType::Vector2 => 2,
            ParamType::Point3 | ParamType::Vector3 | ParamType::Normal3 | ParamType::Rgb => 3,
            _ => 1,
        }
    }

    /// What the values must look like, for type-mismatch messages.
    fn expected_values(self) -> &'static str {
        match self {
            ParamType::Bool => "true or false",
            ParamType::String | ParamType::Texture => "quoted strings",
            ParamType::Spectrum => "numbers or one quoted spectrum name",
            _ => "numbers",
        }
    }
}

impl fmt::Display for ParamType {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// One parsed parameter. Exactly one of `numbers`, `strings`, `bools` is used,
/// depending on `ty` (a `spectrum` uses `numbers` or a single entry in `strings`).
#[derive(Clone, Debug)]
pub struct Param {
    /// Declared type (aliases already resolved).
    pub ty: ParamType,
    /// Parameter name.
    pub name: String,
    /// Location of the `"type name"` declaration.
    pub loc: Loc,
    /// Numeric values, flattened (a point3 list holds 3 numbers per point).
    pub numbers: Vec<f64>,
    /// String values.
    pub strings: Vec<String>,
    /// Boolean values.
    pub bools: Vec<bool>,
    looked_up: Cell<bool>,
}

/// Compares the declaration and values; whether a getter has used it is bookkeeping.
impl PartialEq for Param {
    fn eq(&self, other: &Self) -> bool {
        self.ty == other.ty
            && self.name == other.name
            && self.loc == other.loc
            && self.numbers == other.numbers
            && self.strings == other.strings
            && self.bools == other.bools
    }
}

impl Param {
    /// A parameter with no values yet.
    pub fn new(ty: ParamType, name: impl Into<String>, loc: Loc) -> Self {
        Param {
            ty,
            name: name.into(),
            loc,
            numbers: Vec::new(),
            strings: Vec::new(),
            bools: Vec::new(),
            looked_up: Cell::new(false),
        }
    }

    /// Builder: sets the numeric values.
    pub fn with_numbers(mut self, v: impl IntoIterator<Item = f64>) -> Self {
        self.numbers = v.into_iter().collect();
        self
    }

    /// Builder: sets the string values.
    pub fn with_strings<S: Into<String>>(mut self, v: impl IntoIterator<Item = S>) -> Self {
        self.strings = v.into_iter().map(Into::into).collect();
        self
    }

    /// Builder: sets the boolean values.
    pub fn with_bools(mut self, v: impl IntoIterator<Item = bool>) -> Self {
        self.bools = v.into_iter().collect();
        self
    }

    /// Marks the parameter as consumed.
    pub fn mark_used(&self) {
        self.looked_up.set(true);
    }

    /// Whether a getter (or [`Param::mark_used`]) has consumed the parameter.
    pub fn is_used(&self) -> bool {
        self.looked_up.get()
    }

    fn error(&self, msg: impl fmt::Display) -> SceneError {
        SceneError::at(&self.loc, format!("parameter \"{}\" {msg}", self.name))
    }

    fn expect_type(&self, ty: ParamType) -> SceneResult<()> {
        if self.ty == ty {
            Ok(())
        } else {
            Err(self.error(format_args!("has type {}, expected {ty}", self.ty)))
        }
    }

    fn single<'s, T>(&self, values: &'s [T]) -> SceneResult<&'s T> {
        match values {
            [v] => Ok(v),
            _ => Err(self.error(format_args!("needs a single value, found {}", values.len()))),
        }
    }

    fn tuple<const N: usize>(&self) -> SceneResult<[f32; N]> {
        match self.numbers.as_slice().try_into() {
            Ok(v) => Ok(<[f64; N]>::map(v, |x| x as f32)),
            Err(_) => Err(self.error(format_args!(
                "needs a single {} ({N} numbers), found {} numbers",
                self.ty,
                self.numbers.len()
            ))),
        }
    }

    fn tuples<const N: usize>(&self) -> SceneResult<Vec<[f32; N]>> {
        if !self.numbers.len().is_multiple_of(N) {
            return Err(self.error(format_args!(
                "of type {} needs a multiple of {N} numbers, found {}",
                self.ty,
                self.numbers.len()
            )));
        }
        Ok(self
            .numbers
            .chunks_exact(N)
            .map(|c| std::array::from_fn(|i| c[i] as f32))
            .collect())
    }

    fn int(&self, v: f64) -> SceneResult<i32> {
        if v.fract() == 0.0 && v >= f64::from(i32::MIN) && v <= f64::from(i32::MAX) {
            Ok(v as i32)
        } else {
            Err(self.error(format_args!(
                "has type integer but {v} is not a 32-bit integer"
            )))
        }
    }

    fn spectrum(&self) -> SceneResult<SpectrumValue> {
        match self.ty {
            ParamType::Rgb => Ok(SpectrumValue::Rgb(self.tuple::<3>()?)),
            ParamType::Blackbody => {
                Ok(SpectrumValue::Blackbody(*self.single(&self.numbers)? as f32))
            }
            ParamType::Spectrum => match (self.numbers.as_slice(), self.strings.as_slice()) {
                ([], [name]) => Ok(SpectrumValue::Named(name.clone())),
                (nums, []) if !nums.is_empty() && nums.len().is_multiple_of(2) => {
                    Ok(SpectrumValue::Sampled(
                        nums.chunks_exact(2)
                            .map(|c| (c[0] as f32, c[1] as f32))
                            .collect(),
                    ))
                }
                _ => Err(self.error(
                    "of type spectrum needs (wavelength, value) pairs or one spectrum name",
                )),
            },
            other => Err(self.error(format_args!(
                "has type {other}, expected a spectrum (rgb, spectrum or blackbody)"
            ))),
        }
    }

    /// Checks counts that the declared type fixes; done once the value list is complete.
    fn check_counts(&self) -> SceneResult<()> {
        let n = self.numbers.len();
        match self.ty {
            // A multiple of 3 is an array (rgbgrid's voxels); single values check n = 3.
            ParamType::Rgb if n == 0 || !n.is_multiple_of(3) => Err(self.error(format_args!(
                "of type rgb needs exactly 3 values, found {n}"
            ))),
            ParamType::Blackbody if n != 1 => Err(self.error(format_args!(
                "of type blackbody needs exactly 1 value (a temperature), found {n}"
            ))),
            ParamType::Point2
            | ParamType::Vector2
            | ParamType::Point3
            | ParamType::Vector3
            | ParamType::Normal3
                if !n.is_multiple_of(self.ty.arity()) =>
            {
                Err(self.error(format_args!(
                    "of type {} needs a multiple of {} values, found {n}",
                    self.ty,
                    self.ty.arity()
                )))
            }
            ParamType::Spectrum => match (n, self.strings.len()) {
                (0, 1) => Ok(()),
                (n, 0) if n > 0 && n.is_multiple_of(2) => Ok(()),
                (n, 0) if n > 0 => Err(self.error(format_args!(
                    "of type spectrum needs (wavelength, value) pairs, found {n} values"
                ))),
                _ => Err(self.error(
                    "of type spectrum needs (wavelength, value) pairs or one spectrum name",
                )),
            },
            _ => Ok(()),
        }
    }

    /// Adds one value token, checking it against the declared type.
    fn add_value(&mut self, tok: &Token<'_>) -> SceneResult<()> {
        let mismatch = || {
            SceneError::at(
                &tok.loc,
                format!(
                    "value type mismatch: parameter \"{}\" has type {} and takes {}, found {}",
                    self.name,
                    self.ty,
                    self.ty.expected_values(),
                    tok.kind.describe()
                ),
            )
        };
        match &tok.kind {
            TokenKind::Number(v) => match self.ty {
                ParamType::Bool | ParamType::String | ParamType::Texture => return Err(mismatch()),
                ParamType::Spectrum if !self.strings.is_empty() => return Err(mismatch()),
                ParamType::Integer => {
                    if v.fract() != 0.0 || *v < f64::from(i32::MIN) || *v > f64::from(i32::MAX) {
                        return Err(SceneError::at(
                            &tok.loc,
                            format!(
                                "value type mismatch: parameter \"{}\" has type integer but {v} \
                                 is not a 32-bit integer",
                                self.name
                            ),
                        ));
                    }
                    self.numbers.push(*v);
                }
                _ => self.numbers.push(*v),
            },
            TokenKind::Str(s) => match self.ty {
                ParamType::String | ParamType::Texture => self.strings.push(s.to_string()),
                // pbrt-v3 files and some exporters quote booleans.
                ParamType::Bool => match s.as_ref() {
                    "true" => self.bools.push(true),
                    "false" => self.bools.push(false),
                    _ => return Err(mismatch()),
                },
                ParamType::Spectrum if self.numbers.is_empty() && self.strings.is_empty() => {
                    self.strings.push(s.to_string())
                }
                ParamType::Spectrum if self.numbers.is_empty() => {
                    return Err(SceneError::at(
                        &tok.loc,
                        format!(
                            "wrong number of values: parameter \"{}\" of type spectrum takes \
                             only one spectrum name",
                            self.name
                        ),
                    ))
                }
                _ => return Err(mismatch()),
            },
            TokenKind::Word(w @ ("true" | "false")) if self.ty == ParamType::Bool => {
                self.bools.push(*w == "true")
            }
            _ => return Err(mismatch()),
        }
        Ok(())
    }
}

/// Value of a parameter that denotes a spectral distribution.
#[derive(Clone, Debug, PartialEq)]
pub enum SpectrumValue {
    /// An `rgb` triple, interpreted in the current color space.
    Rgb([f32; 3]),
    /// A `blackbody` temperature in Kelvin.
    Blackbody(f32),
    /// A `spectrum` given as (wavelength nm, value) pairs.
    Sampled(Vec<(f32, f32)>),
    /// A `spectrum` given by name (e.g. `"metal-Cu-eta"`) or as a file name.
    Named(String),
}

/// A float parameter that may instead name a float texture.
#[derive(Clone, Debug, PartialEq)]
pub enum FloatOrTexture {
    /// A constant.
    Value(f32),
    /// The name of a texture.
    Texture(String),
}

/// A spectrum parameter that may instead name a spectrum texture.
#[derive(Clone, Debug, PartialEq)]
pub enum SpectrumOrTexture {
    /// A constant spectrum.
    Value(SpectrumValue),
    /// The name of a texture.
    Texture(String),
}

/// The parameter list of one directive.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ParamSet {
    params: Vec<Param>,
}

impl ParamSet {
    /// An empty list.
    pub fn new() -> Self {
        ParamSet::default()
    }

    /// Appends a parameter without checking for duplicates (for tests and builders).
    pub fn push(&mut self, p: Param) {
        self.params.push(p);
    }

    /// Appends a parameter, rejecting a name that is already present as pbrt-v4 does.
    pub fn try_push(&mut self, p: Param) -> SceneResult<()> {
        if let Some(first) = self.params.iter().find(|q| q.name == p.name) {
            return Err(p.error(format_args!(
                "is given more than once (first at {})",
                first.loc
            )));
        }
        self.params.push(p);
        Ok(())
    }

    /// Appends clones of `defaults`' parameters whose names this set lacks (pbrt-v4's
    /// `Attribute` values: the directive's own parameters take precedence). They are
    /// marked used, since an attribute need not apply to every entity that sees it.
    pub fn add_defaults(&mut self, defaults: &ParamSet) {
        for d in &defaults.params {
            if !self.has(&d.name) {
                let p = d.clone();
                p.mark_used();
                self.params.push(p);
            }
        }
    }

    /// Sets `p`, replacing any parameter of the same name (a later `Attribute` overrides
    /// an earlier one).
    pub fn set(&mut self, p: Param) {
        self.params.retain(|q| q.name != p.name);
        self.params.push(p);
    }

    /// True if there are no parameters.
    pub fn is_empty(&self) -> bool {
        self.params.is_empty()
    }

    /// Number of parameters.
    pub fn len(&self) -> usize {
        self.params.len()
    }

    /// All parameters in source order.
    pub fn iter(&self) -> std::slice::Iter<'_, Param> {
        self.params.iter()
    }

    /// Whether a parameter of this name exists (does not mark it used).
    pub fn has(&self, name: &str) -> bool {
        self.params.iter().any(|p| p.name == name)
    }

    /// Location of the named parameter's declaration (does not mark it used).
    pub fn loc_of(&self, name: &str) -> Option<Loc> {
        self.params
            .iter()
            .find(|p| p.name == name)
            .map(|p| p.loc.clone())
    }

    /// Parameters no getter has looked up: the consumer reports them as unknown.
    pub fn unused(&self) -> Vec<&Param> {
        self.params.iter().filter(|p| !p.is_used()).collect()
    }

    /// Finds a parameter by name and marks it used.
    fn find(&self, name: &str) -> Option<&Param> {
        let p = self.params.iter().find(|p| p.name == name)?;
        p.mark_used();
        Some(p)
    }

    fn find_typed(&self, name: &str, ty: ParamType) -> SceneResult<Option<&Param>> {
        match self.find(name) {
            Some(p) => p.expect_type(ty).map(|()| Some(p)),
            None => Ok(None),
        }
    }

    /// A single `float`, or `default` if absent.
    pub fn get_one_float(&self, name: &str, default: f32) -> SceneResult<f32> {
        match self.find_typed(name, ParamType::Float)? {
            Some(p) => Ok(*p.single(&p.numbers)? as f32),
            None => Ok(default),
        }
    }

    /// A single `integer`, or `default` if absent.
    pub fn get_one_int(&self, name: &str, default: i32) -> SceneResult<i32> {
        match self.find_typed(name, ParamType::Integer)? {
            Some(p) => p.int(*p.single(&p.numbers)?),
            None => Ok(default),
        }
    }

    /// A single `bool`, or `default` if absent.
    pub fn get_one_bool(&self, name: &str, default: bool) -> SceneResult<bool> {
        match self.find_typed(name, ParamType::Bool)? {
            Some(p) => Ok(*p.single(&p.bools)?),
            None => Ok(default),
        }
    }

    /// A single `string`, or `default` if absent.
    pub fn get_one_string(&self, name: &str, default: &str) -> SceneResult<String> {
        match self.find_typed(name, ParamType::String)? {
            Some(p) => Ok(p.single(&p.strings)?.clone()),
            None => Ok(default.to_string()),
        }
    }

    /// A single `point3`, or `default` if absent.
    pub fn get_one_point3(&self, name: &str, default: [f32; 3]) -> SceneResult<[f32; 3]> {
        match self.find_typed(name, ParamType::Point3)? {
            Some(p) => p.tuple::<3>(),
            None => Ok(default),
        }
    }

    /// A single `vector3`, or `default` if absent.
    pub fn get_one_vector3(&self, name: &str, default: [f32; 3]) -> SceneResult<[f32; 3]> {
        match self.find_typed(name, ParamType::Vector3)? {
            Some(p) => p.tuple::<3>(),
            None => Ok(default),
        }
    }

    /// A single `point2`, or `default` if absent.
    pub fn get_one_point2(&self, name: &str, default: [f32; 2]) -> SceneResult<[f32; 2]> {
        match self.find_typed(name, ParamType::Point2)? {
            Some(p) => p.tuple::<2>(),
            None => Ok(default),
        }
    }

    /// All values of a `float` parameter (empty if absent).
    pub fn get_floats(&self, name: &str) -> SceneResult<Vec<f32>> {
        match self.find_typed(name, ParamType::Float)? {
            Some(p) => Ok(p.numbers.iter().map(|&v| v as f32).collect()),
            None => Ok(Vec::new()),
        }
    }

    /// All values of an `integer` parameter (empty if absent).
    pub fn get_ints(&self, name: &str) -> SceneResult<Vec<i32>> {
        match self.find_typed(name, ParamType::Integer)? {
            Some(p) => p.numbers.iter().map(|&v| p.int(v)).collect(),
            None => Ok(Vec::new()),
        }
    }

    fn tuples<const N: usize>(&self, name: &str, ty: ParamType) -> SceneResult<Vec<[f32; N]>> {
        match self.find_typed(name, ty)? {
            Some(p) => p.tuples::<N>(),
            None => Ok(Vec::new()),
        }
    }

    /// All values of a `point3` parameter (empty if absent).
    pub fn get_point3s(&self, name: &str) -> SceneResult<Vec<[f32; 3]>> {
        self.tuples::<3>(name, ParamType::Point3)
    }

    /// All triples of an `rgb` parameter (empty if absent): rgbgrid's voxel arrays.
    pub fn get_rgbs(&self, name: &str) -> SceneResult<Vec<[f32; 3]>> {
        self.tuples::<3>(name, ParamType::Rgb)
    }

    /// All values of a `normal3` parameter (empty if absent).
    pub fn get_normals(&self, name: &str) -> SceneResult<Vec<[f32; 3]>> {
        self.tuples::<3>(name, ParamType::Normal3)
    }

    /// All values of a `vector3` parameter (empty if absent).
    pub fn get_vector3s(&self, name: &str) -> SceneResult<Vec<[f32; 3]>> {
        self.tuples::<3>(name, ParamType::Vector3)
    }

    /// All values of a `point2` parameter (empty if absent).
    pub fn get_point2s(&self, name: &str) -> SceneResult<Vec<[f32; 2]>> {
        self.tuples::<2>(name, ParamType::Point2)
    }

    /// All values of a `vector2` parameter (empty if absent).
    pub fn get_vector2s(&self, name: &str) -> SceneResult<Vec<[f32; 2]>> {
        self.tuples::<2>(name, ParamType::Vector2)
    }

    /// All values of a `string` parameter (empty if absent).
    pub fn get_strings(&self, name: &str) -> SceneResult<Vec<String>> {
        match self.find_typed(name, ParamType::String)? {
            Some(p) => Ok(p.strings.clone()),
            None => Ok(Vec::new()),
        }
    }

    /// All values of a `bool` parameter (empty if absent).
    pub fn get_bools(&self, name: &str) -> SceneResult<Vec<bool>> {
        match self.find_typed(name, ParamType::Bool)? {
            Some(p) => Ok(p.bools.clone()),
            None => Ok(Vec::new()),
        }
    }

    /// The texture name of a `texture` parameter.
    pub fn get_texture(&self, name: &str) -> SceneResult<Option<String>> {
        match self.find_typed(name, ParamType::Texture)? {
            Some(p) => Ok(Some(p.single(&p.strings)?.clone())),
            None => Ok(None),
        }
    }

    /// A spectrum given as `rgb`, `spectrum` or `blackbody`.
    pub fn get_spectrum(&self, name: &str) -> SceneResult<Option<SpectrumValue>> {
        self.find(name).map(Param::spectrum).transpose()
    }

    /// A `float` constant or a `texture` reference.
    pub fn get_float_or_texture(&self, name: &str) -> SceneResult<Option<FloatOrTexture>> {
        let Some(p) = self.find(name) else {
            return Ok(None);
        };
        match p.ty {
            ParamType::Float => Ok(Some(FloatOrTexture::Value(*p.single(&p.numbers)? as f32))),
            ParamType::Texture => Ok(Some(FloatOrTexture::Texture(p.single(&p.strings)?.clone()))),
            other => Err(p.error(format_args!("has type {other}, expected float or texture"))),
        }
    }

    /// A spectrum constant (`rgb`, `spectrum`, `blackbody`) or a `texture` reference.
    pub fn get_spectrum_or_texture(&self, name: &str) -> SceneResult<Option<SpectrumOrTexture>> {
        let Some(p) = self.find(name) else {
            return Ok(None);
        };
        match p.ty {
            ParamType::Texture => Ok(Some(SpectrumOrTexture::Texture(
                p.single(&p.strings)?.clone(),
            ))),
            ParamType::Rgb | ParamType::Spectrum | ParamType::Blackbody => {
                Ok(Some(SpectrumOrTexture::Value(p.spectrum()?)))
            }
            other => Err(p.error(format_args!(
                "has type {other}, expected a spectrum (rgb, spectrum, blackbody) or texture"
            ))),
        }
    }
}

impl<'s> IntoIterator for &'s ParamSet {
    type Item = &'s Param;
    type IntoIter = std::slice::Iter<'s, Param>;
    fn into_iter(self) -> Self::IntoIter {
        self.params.iter()
    }
}

/// Splits a `"type name"` declaration; it must be exactly two words.
fn parse_declaration(decl: &str, loc: &Loc) -> SceneResult<(ParamType, String)> {
    let mut words = decl.split_ascii_whitespace();
    let (Some(ty), Some(name), None) = (words.next(), words.next(), words.next()) else {
        return Err(SceneError::at(
            loc,
            format!("bad parameter declaration \"{decl}\": expected \"type name\""),
        ));
    };
    let ty = ParamType::from_pbrt(ty).ok_or_else(|| {
        SceneError::at(
            loc,
            format!("unknown parameter type \"{ty}\" in declaration \"{decl}\""),
        )
    })?;
    Ok((ty, name.to_string()))
}

/// Parses one `"type name" value | [ values ]`; the next token must be the declaration.
pub fn parse_param(tokens: &mut Tokens<'_>) -> SceneResult<Param> {
    let decl = match tokens.next_token()? {
        Some(Token {
            kind: TokenKind::Str(s),
            loc,
        }) => (s, loc),
        Some(t) => {
            return Err(SceneError::at(
                &t.loc,
                format!(
                    "expected a quoted parameter declaration \"type name\", found {}",
                    t.kind.describe()
                ),
            ))
        }
        None => {
            return Err(SceneError::at(
                &tokens.loc(),
                "unexpected end of file: expected a parameter declaration",
            ))
        }
    };
    let (ty, name) = parse_declaration(&decl.0, &decl.1)?;
    let mut param = Param::new(ty, name, decl.1);
    let no_value = |what: String| {
        format!(
            "expected a value for parameter \"{}\", found {what}",
            param.name
        )
    };
    let Some(tok) = tokens.next_token()? else {
        let msg = format!(
            "unexpected end of file: parameter \"{}\" has no value",
            param.name
        );
        return Err(SceneError::at(&tokens.loc(), msg));
    };
    match &tok.kind {
        TokenKind::LBracket => loop {
            let Some(t) = tokens.next_token()? else {
                let msg = format!(
                    "unbalanced '[': end of file before the ']' closing the values of parameter \"{}\"",
                    param.name
                );
                return Err(SceneError::at(&tok.loc, msg));
            };
            match &t.kind {
                TokenKind::RBracket => break,
                TokenKind::LBracket => {
                    let msg = format!(
                        "unexpected '[' inside the values of parameter \"{}\"",
                        param.name
                    );
                    return Err(SceneError::at(&t.loc, msg));
                }
                TokenKind::Word(w) if !t.kind.is_bool_word() => {
                    let msg = format!(
                        "unbalanced '[': expected ']' to close the values of parameter \"{}\", found '{w}'",
                        param.name
                    );
                    return Err(SceneError::at(&t.loc, msg));
                }
                _ => param.add_value(&t)?,
            }
        },
        TokenKind::RBracket => {
            let msg = format!("unbalanced ']': {}", no_value("']'".to_string()));
            return Err(SceneError::at(&tok.loc, msg));
        }
        TokenKind::Word(_) if !tok.kind.is_bool_word() => {
            return Err(SceneError::at(&tok.loc, no_value(tok.kind.describe())));
        }
        _ => param.add_value(&tok)?,
    }
    param.check_counts()?;
    Ok(param)
}

/// Parses parameters for as long as the next token is a quoted string.
pub fn parse_params(tokens: &mut Tokens<'_>) -> SceneResult<ParamSet> {
    let mut set = ParamSet::new();
    while let Some(Token {
        kind: TokenKind::Str(_),
        ..
    }) = tokens.peek()?
    {
        set.try_push(parse_param(tokens)?)?;
    }
    Ok(set)
}

#[cfg(test)]
mod tests {
    use super::super::lexer::Lexer;
    use super::*;
    use std::sync::Arc;

    fn parse(src: &str) -> SceneResult<ParamSet> {
        let mut ts = Tokens::new(Lexer::new(src, Arc::from("p.pbrt")));
        let set = parse_params(&mut ts)?;
        // Every test input is a complete list.
        assert!(ts.next_token()?.is_none(), "trailing tokens in {src:?}");
        Ok(set)
    }

    fn one(src: &str) -> Param {
        let set = parse(src).expect("parse");
        assert_eq!(set.len(), 1);
        set.iter().next().cloned().expect("one param")
    }

    fn err(src: &str) -> String {
        parse(src).expect_err("should fail").to_string()
    }

    #[test]
    fn type_integer() {
        let p = one("\"integer n\" [1 -2 3]");
        assert_eq!(
            (p.ty, p.name.as_str(), p.numbers.clone()),
            (ParamType::Integer, "n", vec![1.0, -2.0, 3.0])
        );
        let set = parse("\"integer n\" 7").expect("parse");
        assert_eq!(set.get_one_int("n", 0), Ok(7));
        assert_eq!(set.get_ints("n"), Ok(vec![7]));
    }

    #[test]
    fn type_float_bare_and_bracketed() {
        let set = parse("\"float a\" 1.5 \"float b\" [ 2.5 ] \"float c\" [1 2 3]").expect("parse");
        assert_eq!(set.get_one_float("a", 0.0), Ok(1.5));
        assert_eq!(set.get_one_float("b", 0.0), Ok(2.5));
        assert_eq!(set.get_floats("c"), Ok(vec![1.0, 2.0, 3.0]));
        assert_eq!(set.get_one_float("missing", 9.0), Ok(9.0));
        assert_eq!(set.get_floats("missing"), Ok(vec![]));
    }

    #[test]
    fn type_point2_vector2() {
        let set = parse("\"point2 uv\" [0 0 1 1] \"vector2 d\" [1 2]").expect("parse");
        assert_eq!(set.get_point2s("uv"), Ok(vec![[0.0, 0.0], [1.0, 1.0]]));
        assert_eq!(set.get_vector2s("d"), Ok(vec![[1.0, 2.0]]));
        let set = parse("\"point2 c\" [3 4]").expect("parse");
        assert_eq!(set.get_one_point2("c", [0.0; 2]), Ok([3.0, 4.0]));
    }

    #[test]
    fn type_point3_and_alias_point() {
        let set = parse("\"point3 P\" [0 0 0 1 1 1] \"point from\" [1 2 3]").expect("parse");
        assert_eq!(set.get_point3s("P"), Ok(vec![[0.0; 3], [1.0; 3]]));
        assert_eq!(set.iter().nth(1).map(|p| p.ty), Some(ParamType::Point3));
        assert_eq!(set.get_one_point3("from", [0.0; 3]), Ok([1.0, 2.0, 3.0]));
    }

    #[test]
    fn type_vector3_and_alias_vector() {
        let set = parse("\"vector3 a\" [1 0 0] \"vector b\" [0 1 0 0 0 1]").expect("parse");
        assert_eq!(set.get_one_vector3("a", [0.0; 3]), Ok([1.0, 0.0, 0.0]));
        assert_eq!(
            set.get_vector3s("b"),
            Ok(vec![[0.0, 1.0, 0.0], [0.0, 0.0, 1.0]])
        );
    }

    #[test]
    fn type_normal3_and_alias_normal() {
        let set = parse("\"normal3 N\" [0 0 1] \"normal M\" [0 1 0]").expect("parse");
        assert_eq!(set.get_normals("N"), Ok(vec![[0.0, 0.0, 1.0]]));
        assert_eq!(set.get_normals("M"), Ok(vec![[0.0, 1.0, 0.0]]));
    }

    #[test]
    fn type_bool_bare_and_quoted() {
        let set = parse("\"bool a\" true \"bool b\" \"false\" \"bool c\" [ false \"true\" ]")
            .expect("parse");
        assert_eq!(set.get_one_bool("a", false), Ok(true));
        assert_eq!(set.get_one_bool("b", true), Ok(false));
        assert_eq!(set.get_bools("c"), Ok(vec![false, true]));
        assert_eq!(set.get_one_bool("d", true), Ok(true));
    }

    #[test]
    fn type_string() {
        let set =
            parse("\"string filename\" \"a b.exr\" \"string l\" [\"x\" \"y\"]").expect("parse");
        assert_eq!(
            set.get_one_string("filename", ""),
            Ok("a b.exr".to_string())
        );
        assert_eq!(
            set.get_strings("l"),
            Ok(vec!["x".to_string(), "y".to_string()])
        );
        assert_eq!(set.get_one_string("none", "dflt"), Ok("dflt".to_string()));
    }

    #[test]
    fn type_texture() {
        let set =
            parse("\"texture reflectance\" \"checks\" \"float roughness\" 0.1").expect("parse");
        assert_eq!(
            set.get_texture("reflectance"),
            Ok(Some("checks".to_string()))
        );
        assert_eq!(set.get_texture("none"), Ok(None));
        assert_eq!(
            set.get_spectrum_or_texture("reflectance"),
            Ok(Some(SpectrumOrTexture::Texture("checks".to_string())))
        );
        assert_eq!(
            set.get_float_or_texture("roughness"),
            Ok(Some(FloatOrTexture::Value(0.1)))
        );
        let set = parse("\"texture roughness\" \"bumps\"").expect("parse");
        assert_eq!(
            set.get_float_or_texture("roughness"),
            Ok(Some(FloatOrTexture::Texture("bumps".to_string())))
        );
    }

    #[test]
    fn type_rgb_and_alias_color() {
        let set = parse("\"rgb Kd\" [0.1 0.2 0.3] \"color L\" [1 1 1]").expect("parse");
        assert_eq!(
            set.get_spectrum("Kd"),
            Ok(Some(SpectrumValue::Rgb([0.1, 0.2, 0.3])))
        );
        assert_eq!(set.iter().nth(1).map(|p| p.ty), Some(ParamType::Rgb));
        assert_eq!(
            set.get_spectrum_or_texture("L"),
            Ok(Some(SpectrumOrTexture::Value(SpectrumValue::Rgb([1.0; 3]))))
        );
    }

    #[test]
    fn type_spectrum_pairs_and_name() {
        let set = parse("\"spectrum a\" [300 0.5 800 1.5] \"spectrum eta\" \"metal-Cu-eta\"")
            .expect("parse");
        assert_eq!(
            set.get_spectrum("a"),
            Ok(Some(SpectrumValue::Sampled(vec![
                (300.0, 0.5),
                (800.0, 1.5)
            ])))
        );
        assert_eq!(
            set.get_spectrum("eta"),
            Ok(Some(SpectrumValue::Named("metal-Cu-eta".to_string())))
        );
        let set = parse("\"spectrum f\" [ \"spd/data.spd\" ]").expect("parse");
        assert_eq!(
            set.get_spectrum("f"),
            Ok(Some(SpectrumValue::Named("spd/data.spd".to_string())))
        );
    }

    #[test]
    fn type_blackbody() {
        let set = parse("\"blackbody L\" 6500 \"blackbody M\" [3000]").expect("parse");
        assert_eq!(
            set.get_spectrum("L"),
            Ok(Some(SpectrumValue::Blackbody(6500.0)))
        );
        assert_eq!(
            set.get_spectrum("M"),
            Ok(Some(SpectrumValue::Blackbody(3000.0)))
        );
        assert_eq!(set.get_spectrum("none"), Ok(None));
    }

    #[test]
    fn declaration_whitespace_is_flexible() {
        let p = one("\" float\t fov \" 45");
        assert_eq!((p.ty, p.name.as_str()), (ParamType::Float, "fov"));
        assert_eq!(p.loc.to_string(), "p.pbrt:1:1");
    }

    #[test]
    fn unused_tracking() {
        let set = parse("\"float a\" 1 \"float b\" 2 \"integer c\" 3").expect("parse");
        assert!(set.has("a") && !set.has("z"));
        assert_eq!(set.loc_of("b").map(|l| l.col), Some(13));
        let _ = set.get_one_float("a", 0.0);
        let _ = set.get_one_float("c", 0.0); // wrong type still counts as looked up
        let unused: Vec<&str> = set.unused().iter().map(|p| p.name.as_str()).collect();
        assert_eq!(unused, vec!["b"]);
    }

    #[test]
    fn builder_push() {
        let loc = Loc::new("b", 1, 1);
        let mut set = ParamSet::new();
        assert!(set.is_empty());
        set.push(Param::new(ParamType::String, "s", loc.clone()).with_strings(["x"]));
        set.push(Param::new(ParamType::Bool, "b", loc.clone()).with_bools([true]));
        set.push(Param::new(ParamType::Integer, "i", loc).with_numbers([2.5]));
        assert_eq!(set.get_one_string("s", ""), Ok("x".to_string()));
        assert_eq!(set.get_one_bool("b", false), Ok(true));
        // Builders can bypass parse-time checks; getters still refuse bad values.
        assert_eq!(
            set.get_one_int("i", 0).map_err(|e| e.to_string()),
            Err(
                "b:1:1: parameter \"i\" has type integer but 2.5 is not a 32-bit integer"
                    .to_string()
            )
        );
    }

    #[test]
    fn error_getter_type_mismatch() {
        let set = parse("\n  \"integer fov\" 45").expect("parse");
        assert_eq!(
            set.get_one_float("fov", 0.0).map_err(|e| e.to_string()),
            Err("p.pbrt:2:3: parameter \"fov\" has type integer, expected float".to_string())
        );
        let set = parse("\"float Kd\" 0.5").expect("parse");
        assert_eq!(
            set.get_spectrum("Kd").map_err(|e| e.to_string()),
            Err("p.pbrt:1:1: parameter \"Kd\" has type float, expected a spectrum (rgb, spectrum or blackbody)"
                .to_string())
        );
        assert_eq!(
            set.get_texture("Kd").map_err(|e| e.to_string()),
            Err("p.pbrt:1:1: parameter \"Kd\" has type float, expected texture".to_string())
        );
        let set = parse("\"rgb r\" [1 1 1]").expect("parse");
        assert_eq!(
            set.get_float_or_texture("r").map_err(|e| e.to_string()),
            Err("p.pbrt:1:1: parameter \"r\" has type rgb, expected float or texture".to_string())
        );
    }

    #[test]
    fn error_getter_wrong_count() {
        let set = parse("\"float fov\" [1 2] \"point3 p\" [1 2 3 4 5 6]").expect("parse");
        assert_eq!(
            set.get_one_float("fov", 0.0).map_err(|e| e.to_string()),
            Err("p.pbrt:1:1: parameter \"fov\" needs a single value, found 2".to_string())
        );
        assert_eq!(
            set.get_one_point3("p", [0.0; 3]).map_err(|e| e.to_string()),
            Err(
                "p.pbrt:1:19: parameter \"p\" needs a single point3 (3 numbers), found 6 numbers"
                    .to_string()
            )
        );
    }

    #[test]
    fn error_bad_declaration() {
        assert_eq!(
            err("\"floatfov\" 1"),
            "p.pbrt:1:1: bad parameter declaration \"floatfov\": expected \"type name\""
        );
        assert_eq!(
            err("\"float a b\" 1"),
            "p.pbrt:1:1: bad parameter declaration \"float a b\": expected \"type name\""
        );
    }

    #[test]
    fn error_unknown_type() {
        assert_eq!(
            err("\"float a\" 1\n\"flaot fov\" 1"),
            "p.pbrt:2:1: unknown parameter type \"flaot\" in declaration \"flaot fov\""
        );
    }

    #[test]
    fn error_value_type_mismatch() {
        assert_eq!(
            err("\"float fov\" \"wide\""),
            "p.pbrt:1:13: value type mismatch: parameter \"fov\" has type float and takes numbers, found string \"wide\""
        );
        assert_eq!(
            err("\"string s\" [\"a\" 2]"),
            "p.pbrt:1:17: value type mismatch: parameter \"s\" has type string and takes quoted strings, found number 2"
        );
        assert_eq!(
            err("\"bool b\" \"yes\""),
            "p.pbrt:1:10: value type mismatch: parameter \"b\" has type bool and takes true or false, found string \"yes\""
        );
        assert_eq!(
            err("\"float f\" true"),
            "p.pbrt:1:11: value type mismatch: parameter \"f\" has type float and takes numbers, found 'true'"
        );
        assert_eq!(
            err("\"spectrum s\" [\"a\" 1]"),
            "p.pbrt:1:19: value type mismatch: parameter \"s\" has type spectrum and takes numbers or one quoted spectrum name, found number 1"
        );
        assert_eq!(
            err("\"integer n\" [1 2.5]"),
            "p.pbrt:1:16: value type mismatch: parameter \"n\" has type integer but 2.5 is not a 32-bit integer"
        );
    }

    #[test]
    fn error_wrong_value_counts() {
        assert_eq!(
            err("\"rgb Kd\" [1 2]"),
            "p.pbrt:1:1: parameter \"Kd\" of type rgb needs exactly 3 values, found 2"
        );
        assert_eq!(
            err("\"blackbody L\" [1 2]"),
            "p.pbrt:1:1: parameter \"L\" of type blackbody needs exactly 1 value (a temperature), found 2"
        );
        assert_eq!(
            err("\"point3 P\" [1 2 3 4]"),
            "p.pbrt:1:1: parameter \"P\" of type point3 needs a multiple of 3 values, found 4"
        );
        assert_eq!(
            err("\"spectrum s\" [400 1 500]"),
            "p.pbrt:1:1: parameter \"s\" of type spectrum needs (wavelength, value) pairs, found 3 values"
        );
        assert_eq!(
            err("\"spectrum s\" [\"a\" \"b\"]"),
            "p.pbrt:1:19: wrong number of values: parameter \"s\" of type spectrum takes only one spectrum name"
        );
        assert_eq!(
            err("\"spectrum s\" []"),
            "p.pbrt:1:1: parameter \"s\" of type spectrum needs (wavelength, value) pairs or one spectrum name"
        );
    }

    #[test]
    fn error_duplicate_parameter() {
        assert_eq!(
            err("\"float a\" 1\n \"integer a\" 2"),
            "p.pbrt:2:2: parameter \"a\" is given more than once (first at p.pbrt:1:1)"
        );
    }

    #[test]
    fn error_brackets_and_eof() {
        assert_eq!(
            err("\"float a\" [1 2"),
            "p.pbrt:1:11: unbalanced '[': end of file before the ']' closing the values of parameter \"a\""
        );
        assert_eq!(
            err("\"float a\" [1 2 Shape"),
            "p.pbrt:1:16: unbalanced '[': expected ']' to close the values of parameter \"a\", found 'Shape'"
        );
        assert_eq!(
            err("\"float a\" [1 [2]]"),
            "p.pbrt:1:14: unexpected '[' inside the values of parameter \"a\""
        );
        assert_eq!(
            err("\"float a\" ]"),
            "p.pbrt:1:11: unbalanced ']': expected a value for parameter \"a\", found ']'"
        );
        assert_eq!(
            err("\"float a\"  "),
            "p.pbrt:1:12: unexpected end of file: parameter \"a\" has no value"
        );
    }
}
