//! The asset library as data: object categories, their placement annotations (ProcTHOR-style
//! room weights, anchors, receptacle children, groups) and their variants built from MuJoCo
//! primitives, read from TOML. The built-in library is `assets/library.toml`, embedded in the
//! binary; [`AssetLibrary::from_path`] loads another file of the same format (documented at the
//! top of that file).
//!
//! Loading resolves names to indices and checks everything a generator relies on; every error
//! names the file, the field and the value. Each variant is recentred so that its footprint
//! centre is the object-frame origin; its lowest point must already be at z = 0.

use std::collections::BTreeMap;
use std::path::Path;
use std::sync::OnceLock;

use serde::Deserialize;

use super::geometry::{euler_quat, parts_aabb};
use super::spec::{Aabb, Part, PlacementKind, RoomType, Shape, Split};
use super::TARGET_CATEGORIES;

/// The built-in library's text.
const BUILTIN_TOML: &str = include_str!("../../assets/library.toml");

/// Why a library could not be loaded.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum AssetError {
    /// The file could not be read.
    #[error("{path}: cannot read: {message}")]
    Io {
        /// File path.
        path: String,
        /// The I/O error.
        message: String,
    },
    /// The text is not valid TOML of the library's shape (unknown key, wrong type, ...).
    #[error("{origin}: {message}")]
    Parse {
        /// File name or `builtin`.
        origin: String,
        /// Parser message (with line and column).
        message: String,
    },
    /// A field has a value the generator cannot use.
    #[error("{origin}: {field} = {value}: {reason}")]
    Invalid {
        /// File name or `builtin`.
        origin: String,
        /// Dotted path of the field, e.g. `category.Mug.variant[mug_a].scale`.
        field: String,
        /// The value, formatted.
        value: String,
        /// What is wrong.
        reason: String,
    },
}

/// Which house splits may use a variant.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum VariantSplit {
    /// Training houses only.
    Train,
    /// Validation houses only.
    Val,
    /// Test houses only.
    Test,
    /// Houses of every split.
    Any,
}

impl From<Split> for VariantSplit {
    fn from(split: Split) -> VariantSplit {
        match split {
            Split::Train => VariantSplit::Train,
            Split::Val => VariantSplit::Val,
            Split::Test => VariantSplit::Test,
        }
    }
}

impl VariantSplit {
    /// Whether a house of `split` may use a variant of this split.
    pub fn allows(self, split: Split) -> bool {
        matches!(
            (self, split),
            (VariantSplit::Any, _)
                | (VariantSplit::Train, Split::Train)
                | (VariantSplit::Val, Split::Val)
                | (VariantSplit::Test, Split::Test)
        )
    }
}

/// Where a part's colour comes from.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum PartColor {
    /// Slot of the colour scheme drawn for the instance.
    Slot(usize),
    /// A fixed RGB colour.
    Fixed([f32; 3]),
}

/// One part of a variant in the object frame at scale 1 (m).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PartTemplate {
    /// Shape, sized as MuJoCo's `size` attribute.
    pub shape: Shape,
    /// Centre in the object frame (m).
    pub pos: [f64; 3],
    /// Orientation in the object frame (w, x, y, z).
    pub quat: [f64; 4],
    /// Colour source.
    pub color: PartColor,
    /// Whether it collides.
    pub collide: bool,
}

/// One shape-and-palette variant of a category.
#[derive(Debug, Clone, PartialEq)]
pub struct Variant {
    /// Name, unique within the category.
    pub name: String,
    /// Splits that may use it.
    pub split: VariantSplit,
    /// How it is placed (the category's kind unless the variant overrides it).
    pub placement: PlacementKind,
    /// Uniform scale factor range `[lo, hi]`.
    pub scale: [f64; 2],
    /// Colour schemes, each a list of slot colours (RGB in [0, 1]).
    pub palettes: Vec<Vec<[f32; 3]>>,
    /// Parts, recentred (footprint centre at the origin, base at z = 0).
    pub parts: Vec<PartTemplate>,
    /// Index of the part whose top face carries small objects (receptacles).
    pub surface: Option<usize>,
    /// Object-frame bounding box of the parts at scale 1 (m).
    pub bounds: Aabb,
}

/// How the members of a furniture group stand around their parent.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Arrangement {
    /// Along the parent's sides, facing it (chairs around a dining table).
    Around,
    /// In front of the parent, facing it (a chair at a desk).
    Front,
    /// Left and right of the parent, backs aligned, same heading (night stands by a bed).
    Beside,
}

/// Members of a furniture group placed with a parent (ProcTHOR's semantic asset groups).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Companion {
    /// Category index.
    pub category: usize,
    /// Fewest members.
    pub min: u32,
    /// Most members.
    pub max: u32,
    /// Arrangement.
    pub arrangement: Arrangement,
}

/// A child category a receptacle may carry, with ProcTHOR's empirical probability.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ChildSpawn {
    /// Category index.
    pub category: usize,
    /// Base probability of spawning it on one receptacle.
    pub probability: f64,
}

/// An object category with its placement annotations and variants.
#[derive(Debug, Clone, PartialEq)]
pub struct Category {
    /// Name (e.g. `Mug`).
    pub name: String,
    /// Whether it is one of the 16 ObjectNav targets.
    pub target: bool,
    /// Default placement kind.
    pub placement: PlacementKind,
    /// ProcTHOR room weight 0/1/2 per room type (in [`RoomType::ALL`] order).
    pub room_weights: [u8; 4],
    /// Whether a room may hold more than one.
    pub multiple_per_room: bool,
    /// Child categories it can carry (receptacles).
    pub children: Vec<ChildSpawn>,
    /// Added to its children's spawn probability (ProcTHOR default 0.2).
    pub parent_bias: f64,
    /// Added to its own spawn probability as a child.
    pub child_bias: f64,
    /// Furniture placed together with it.
    pub companions: Vec<Companion>,
    /// Probability of a hanging instance per room type when the room has none yet (wall TVs).
    pub wall_mount: [f64; 4],
    /// Hanging categories: probability of 0, 1, 2, ... instances per room with weight > 0.
    pub count_probs: Vec<f64>,
    /// Whether a variant may appear only once per house (paintings).
    pub unique_per_house: bool,
    /// Probability that an instance gets a random colour in slot 0.
    pub random_color: f64,
    /// Variants.
    pub variants: Vec<Variant>,
}

impl Category {
    /// Room weight for a room type.
    pub fn weight(&self, room: RoomType) -> u8 {
        self.room_weights[room_index(room)]
    }

    /// Indices of the variants a house of `split` may use with one of the placement `kinds`.
    pub fn variants_for(&self, split: Split, kinds: &[PlacementKind]) -> Vec<usize> {
        (0..self.variants.len())
            .filter(|&i| {
                self.variants[i].split.allows(split) && kinds.contains(&self.variants[i].placement)
            })
            .collect()
    }
}

/// A category every room of a type must try to hold, placed before anything else (ProcTHOR's
/// priority types), with children put on top of it.
#[derive(Debug, Clone, PartialEq)]
pub struct MustPlace {
    /// Category index.
    pub category: usize,
    /// Child category indices placed on it for sure.
    pub children: Vec<usize>,
}

/// Colour palettes for walls, floors and door frames (RGB in [0, 1]).
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Materials {
    /// Wall paint colours.
    pub wall_colors: Vec<[f32; 3]>,
    /// Floor colours (woods, tiles).
    pub floor_colors: Vec<[f32; 3]>,
    /// Door frame and leaf colours.
    pub door_colors: Vec<[f32; 3]>,
}

/// A loaded, checked asset library.
#[derive(Debug, Clone, PartialEq)]
pub struct AssetLibrary {
    origin: String,
    categories: Vec<Category>,
    must_place: [Vec<MustPlace>; 4],
    materials: Materials,
}

/// Index of a room type in [`RoomType::ALL`].
pub fn room_index(room: RoomType) -> usize {
    match room {
        RoomType::Kitchen => 0,
        RoomType::LivingRoom => 1,
        RoomType::Bedroom => 2,
        RoomType::Bathroom => 3,
    }
}

// ---- file layout (serde) -------------------------------------------------------------------

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct LibraryFile {
    materials: Materials,
    #[serde(default)]
    rooms: BTreeMap<String, RoomFile>,
    category: BTreeMap<String, CategoryFile>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RoomFile {
    #[serde(default)]
    must_place: Vec<MustPlaceFile>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct MustPlaceFile {
    category: String,
    #[serde(default)]
    children: Vec<String>,
}

fn default_parent_bias() -> f64 {
    0.2
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct CategoryFile {
    #[serde(default)]
    target: bool,
    placement: PlacementKind,
    #[serde(default)]
    rooms: BTreeMap<String, i64>,
    #[serde(default)]
    multiple_per_room: bool,
    #[serde(default)]
    children: BTreeMap<String, f64>,
    #[serde(default = "default_parent_bias")]
    parent_bias: f64,
    #[serde(default)]
    child_bias: f64,
    #[serde(default)]
    companions: Vec<CompanionFile>,
    #[serde(default)]
    wall_mount: BTreeMap<String, f64>,
    #[serde(default)]
    count_probs: Vec<f64>,
    #[serde(default)]
    unique_per_house: bool,
    #[serde(default)]
    random_color: f64,
    #[serde(default)]
    variant: Vec<VariantFile>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct CompanionFile {
    category: String,
    min: u32,
    max: u32,
    arrangement: Arrangement,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct VariantFile {
    name: String,
    split: VariantSplit,
    like: Option<String>,
    placement: Option<PlacementKind>,
    scale: Option<[f64; 2]>,
    palettes: Option<Vec<Vec<[f32; 3]>>>,
    parts: Option<Vec<PartFile>>,
}

#[derive(Deserialize, Clone)]
#[serde(deny_unknown_fields)]
struct PartFile {
    #[serde(rename = "box")]
    box_: Option<[f64; 3]>,
    cylinder: Option<[f64; 2]>,
    capsule: Option<[f64; 2]>,
    sphere: Option<f64>,
    ellipsoid: Option<[f64; 3]>,
    pos: [f64; 3],
    euler: Option<[f64; 3]>,
    color: Option<usize>,
    rgb: Option<[f32; 3]>,
    collide: Option<bool>,
    surface: Option<bool>,
}

// ---- loading ------------------------------------------------------------------------------

/// Builds `AssetError::Invalid`.
struct Ctx<'a> {
    origin: &'a str,
}

impl Ctx<'_> {
    fn err(
        &self,
        field: impl Into<String>,
        value: impl std::fmt::Debug,
        reason: impl Into<String>,
    ) -> AssetError {
        AssetError::Invalid {
            origin: self.origin.to_string(),
            field: field.into(),
            value: format!("{value:?}"),
            reason: reason.into(),
        }
    }

    fn room_type(&self, field: &str, name: &str) -> Result<RoomType, AssetError> {
        RoomType::ALL
            .into_iter()
            .find(|r| r.name() == name)
            .ok_or_else(|| {
                self.err(
                    field,
                    name,
                    "unknown room type (Kitchen, LivingRoom, Bedroom, Bathroom)",
                )
            })
    }

    fn probability(&self, field: &str, p: f64) -> Result<f64, AssetError> {
        if (0.0..=1.0).contains(&p) {
            Ok(p)
        } else {
            Err(self.err(field, p, "must be a probability in [0, 1]"))
        }
    }

    /// Per-room-type table from `{ RoomName = value }`.
    fn room_table<T: Copy + Default>(
        &self,
        field: &str,
        table: &BTreeMap<String, T>,
        check: impl Fn(&str, T) -> Result<T, AssetError>,
    ) -> Result<[T; 4], AssetError> {
        let mut out = [T::default(); 4];
        for (name, &v) in table {
            let f = format!("{field}.{name}");
            out[room_index(self.room_type(&f, name)?)] = check(&f, v)?;
        }
        Ok(out)
    }
}

impl AssetLibrary {
    /// The built-in library (`assets/library.toml`), parsed once.
    ///
    /// # Panics
    /// If the embedded file is invalid, which the unit tests rule out.
    pub fn builtin() -> &'static AssetLibrary {
        static LIB: OnceLock<AssetLibrary> = OnceLock::new();
        LIB.get_or_init(
            || match AssetLibrary::from_toml_str(BUILTIN_TOML, "builtin") {
                Ok(lib) => lib,
                Err(e) => panic!("built-in asset library is invalid: {e}"),
            },
        )
    }

    /// Reads and checks a library file.
    ///
    /// # Errors
    /// [`AssetError::Io`] if the file cannot be read, else as [`AssetLibrary::from_toml_str`].
    pub fn from_path(path: impl AsRef<Path>) -> Result<AssetLibrary, AssetError> {
        let path = path.as_ref();
        let text = std::fs::read_to_string(path).map_err(|e| AssetError::Io {
            path: path.display().to_string(),
            message: e.to_string(),
        })?;
        AssetLibrary::from_toml_str(&text, &path.display().to_string())
    }

    /// Parses and checks a library; `origin` names it in errors (a file name or `builtin`).
    ///
    /// # Errors
    /// [`AssetError::Parse`] for malformed TOML or unknown keys; [`AssetError::Invalid`] for an
    /// unknown room type or category, a room weight other than 0/1/2, a bad probability or
    /// scale range, a part without exactly one shape or with a non-positive size, a colour slot
    /// outside the palettes, a variant not standing on z = 0, a missing or misflagged target
    /// category, a receptacle variant without a surface part, and similar.
    pub fn from_toml_str(text: &str, origin: &str) -> Result<AssetLibrary, AssetError> {
        let file: LibraryFile = toml::from_str(text).map_err(|e| AssetError::Parse {
            origin: origin.to_string(),
            message: e.to_string(),
        })?;
        let ctx = Ctx { origin };
        for (field, list) in [
            ("materials.wall_colors", &file.materials.wall_colors),
            ("materials.floor_colors", &file.materials.floor_colors),
            ("materials.door_colors", &file.materials.door_colors),
        ] {
            check_colors(&ctx, field, list)?;
            if list.is_empty() {
                return Err(ctx.err(field, list, "needs at least one colour"));
            }
        }
        let names: Vec<&String> = file.category.keys().collect();
        let index_of = |field: &str, name: &str| -> Result<usize, AssetError> {
            names
                .iter()
                .position(|n| n.as_str() == name)
                .ok_or_else(|| ctx.err(field, name, "unknown category"))
        };
        let mut categories = Vec::with_capacity(file.category.len());
        for (name, c) in &file.category {
            categories.push(load_category(&ctx, name, c, &index_of)?);
        }
        // targets: the official 16 exist and are flagged, nothing else is
        for t in TARGET_CATEGORIES {
            match categories.iter().find(|c| c.name == t) {
                Some(c) if c.target => {}
                Some(_) => {
                    return Err(ctx.err(
                        format!("category.{t}.target"),
                        false,
                        "ObjectNav targets must be flagged",
                    ))
                }
                None => return Err(ctx.err("category", t, "missing ObjectNav target category")),
            }
        }
        if let Some(c) = categories
            .iter()
            .find(|c| c.target && !super::is_target(&c.name))
        {
            return Err(ctx.err(
                format!("category.{}.target", c.name),
                true,
                "not one of the 16 ObjectNav targets",
            ));
        }
        // receptacles need a surface on every variant
        for c in &categories {
            if c.children.is_empty() {
                continue;
            }
            if let Some(v) = c.variants.iter().find(|v| v.surface.is_none()) {
                return Err(ctx.err(
                    format!("category.{}.variant[{}].parts", c.name, v.name),
                    "no surface part",
                    "categories with children need a `surface = true` part in every variant",
                ));
            }
        }
        let mut must_place: [Vec<MustPlace>; 4] = Default::default();
        for (room_name, room) in &file.rooms {
            let field = format!("rooms.{room_name}");
            let rt = ctx.room_type(&field, room_name)?;
            for (k, m) in room.must_place.iter().enumerate() {
                let f = format!("{field}.must_place[{k}]");
                let category = index_of(&format!("{f}.category"), &m.category)?;
                let mut children = Vec::new();
                for ch in &m.children {
                    let ci = index_of(&format!("{f}.children"), ch)?;
                    if !categories[category]
                        .children
                        .iter()
                        .any(|s| s.category == ci)
                    {
                        return Err(ctx.err(
                            format!("{f}.children"),
                            ch,
                            format!("not a child category of {}", m.category),
                        ));
                    }
                    children.push(ci);
                }
                must_place[room_index(rt)].push(MustPlace { category, children });
            }
        }
        Ok(AssetLibrary {
            origin: origin.to_string(),
            categories,
            must_place,
            materials: file.materials,
        })
    }

    /// Where it was loaded from (`builtin` or the file name).
    pub fn origin(&self) -> &str {
        &self.origin
    }

    /// All categories, sorted by name.
    pub fn categories(&self) -> &[Category] {
        &self.categories
    }

    /// Category by index.
    pub fn category_at(&self, index: usize) -> &Category {
        &self.categories[index]
    }

    /// Category by name.
    pub fn category(&self, name: &str) -> Option<&Category> {
        self.categories.iter().find(|c| c.name == name)
    }

    /// Index of a category by name.
    pub fn category_index(&self, name: &str) -> Option<usize> {
        self.categories.iter().position(|c| c.name == name)
    }

    /// The must-place list of a room type, in file order.
    pub fn must_place(&self, room: RoomType) -> &[MustPlace] {
        &self.must_place[room_index(room)]
    }

    /// Colour palettes.
    pub fn materials(&self) -> &Materials {
        &self.materials
    }
}

fn check_colors(ctx: &Ctx, field: &str, colors: &[[f32; 3]]) -> Result<(), AssetError> {
    match colors
        .iter()
        .find(|c| c.iter().any(|v| !(0.0..=1.0).contains(v)))
    {
        Some(c) => Err(ctx.err(field, c, "colour components must be in [0, 1]")),
        None => Ok(()),
    }
}

fn load_category(
    ctx: &Ctx,
    name: &str,
    c: &CategoryFile,
    index_of: &dyn Fn(&str, &str) -> Result<usize, AssetError>,
) -> Result<Category, AssetError> {
    let f = format!("category.{name}");
    let room_weights = ctx.room_table(&format!("{f}.rooms"), &c.rooms, |field, w| match w {
        0..=2 => Ok(w),
        _ => Err(ctx.err(field, w, "room weight must be 0, 1 or 2")),
    })?;
    let room_weights = room_weights.map(|w| w as u8);
    let wall_mount = ctx.room_table(&format!("{f}.wall_mount"), &c.wall_mount, |field, p| {
        ctx.probability(field, p)
    })?;
    let mut children = Vec::new();
    for (child, &p) in &c.children {
        let field = format!("{f}.children.{child}");
        children.push(ChildSpawn {
            category: index_of(&field, child)?,
            probability: ctx.probability(&field, p)?,
        });
    }
    for (field, v) in [
        ("parent_bias", c.parent_bias),
        ("child_bias", c.child_bias),
        ("random_color", c.random_color),
    ] {
        if !(-1.0..=1.0).contains(&v) {
            return Err(ctx.err(format!("{f}.{field}"), v, "must be in [-1, 1]"));
        }
    }
    ctx.probability(&format!("{f}.random_color"), c.random_color)?;
    let mut companions = Vec::new();
    for (k, m) in c.companions.iter().enumerate() {
        let field = format!("{f}.companions[{k}]");
        if m.min > m.max || m.max > 8 {
            return Err(ctx.err(format!("{field}.max"), [m.min, m.max], "need min ≤ max ≤ 8"));
        }
        companions.push(Companion {
            category: index_of(&format!("{field}.category"), &m.category)?,
            min: m.min,
            max: m.max,
            arrangement: m.arrangement,
        });
    }
    for (k, &p) in c.count_probs.iter().enumerate() {
        ctx.probability(&format!("{f}.count_probs[{k}]"), p)?;
    }
    let sum: f64 = c.count_probs.iter().sum();
    if !c.count_probs.is_empty() && (sum - 1.0).abs() > 1e-6 {
        return Err(ctx.err(
            format!("{f}.count_probs"),
            &c.count_probs,
            "probabilities must sum to 1",
        ));
    }
    if c.variant.is_empty() {
        return Err(ctx.err(
            format!("{f}.variant"),
            "[]",
            "a category needs at least one variant",
        ));
    }
    let mut variants: Vec<Variant> = Vec::new();
    for v in &c.variant {
        let vf = format!("{f}.variant[{}]", v.name);
        if variants.iter().any(|o| o.name == v.name) {
            return Err(ctx.err(format!("{vf}.name"), &v.name, "duplicate variant name"));
        }
        let base = match &v.like {
            Some(l) => Some(variants.iter().find(|o| &o.name == l).ok_or_else(|| {
                ctx.err(format!("{vf}.like"), l, "no earlier variant of this name")
            })?),
            None => None,
        };
        let variant = load_variant(ctx, &vf, v, base, c.placement)?;
        variants.push(variant);
    }
    Ok(Category {
        name: name.to_string(),
        target: c.target,
        placement: c.placement,
        room_weights,
        multiple_per_room: c.multiple_per_room,
        children,
        parent_bias: c.parent_bias,
        child_bias: c.child_bias,
        companions,
        wall_mount,
        count_probs: c.count_probs.clone(),
        unique_per_house: c.unique_per_house,
        random_color: c.random_color,
        variants,
    })
}

fn load_variant(
    ctx: &Ctx,
    vf: &str,
    v: &VariantFile,
    base: Option<&Variant>,
    default_kind: PlacementKind,
) -> Result<Variant, AssetError> {
    let scale = v.scale.or(base.map(|b| b.scale)).unwrap_or([1.0, 1.0]);
    if !(scale[0].is_finite() && scale[1].is_finite() && scale[0] > 0.0 && scale[0] <= scale[1]) {
        return Err(ctx.err(format!("{vf}.scale"), scale, "need 0 < lo ≤ hi"));
    }
    let palettes = v
        .palettes
        .clone()
        .or(base.map(|b| b.palettes.clone()))
        .unwrap_or_default();
    for (k, p) in palettes.iter().enumerate() {
        check_colors(ctx, &format!("{vf}.palettes[{k}]"), p)?;
    }
    let placement = v
        .placement
        .or(base.map(|b| b.placement))
        .unwrap_or(default_kind);
    let (mut parts, surface) = match (&v.parts, base) {
        (Some(files), _) => load_parts(ctx, vf, files)?,
        (None, Some(b)) => (b.parts.clone(), b.surface),
        (None, None) => {
            return Err(ctx.err(
                format!("{vf}.parts"),
                "none",
                "a variant needs parts or `like`",
            ))
        }
    };
    // colour slots must exist in every scheme
    let slots = palettes.iter().map(Vec::len).min().unwrap_or(0);
    for (k, p) in parts.iter().enumerate() {
        if let PartColor::Slot(s) = p.color {
            if s >= slots {
                return Err(ctx.err(
                    format!("{vf}.parts[{k}].color"),
                    s,
                    format!("every palette needs this slot (smallest palette has {slots} colours)"),
                ));
            }
        }
    }
    // recentre on the footprint, base on z = 0
    let instance: Vec<Part> = parts
        .iter()
        .map(|p| Part {
            shape: p.shape,
            pos: p.pos,
            quat: p.quat,
            rgba: [1.0; 4],
            collide: p.collide,
        })
        .collect();
    let Some(bb) = parts_aabb(&instance) else {
        return Err(ctx.err(
            format!("{vf}.parts"),
            "[]",
            "a variant needs at least one part",
        ));
    };
    if bb.min[2].abs() > 1e-6 {
        return Err(ctx.err(
            format!("{vf}.parts"),
            bb.min[2],
            "lowest point must be at z = 0",
        ));
    }
    let shift = [
        0.5 * (bb.min[0] + bb.max[0]),
        0.5 * (bb.min[1] + bb.max[1]),
        bb.min[2],
    ];
    for p in &mut parts {
        for (c, s) in p.pos.iter_mut().zip(shift) {
            *c -= s;
        }
    }
    let bounds = Aabb {
        min: [bb.min[0] - shift[0], bb.min[1] - shift[1], 0.0],
        max: [
            bb.max[0] - shift[0],
            bb.max[1] - shift[1],
            bb.max[2] - shift[2],
        ],
    };
    Ok(Variant {
        name: v.name.clone(),
        split: v.split,
        placement,
        scale,
        palettes,
        parts,
        surface,
        bounds,
    })
}

fn load_parts(
    ctx: &Ctx,
    vf: &str,
    files: &[PartFile],
) -> Result<(Vec<PartTemplate>, Option<usize>), AssetError> {
    let mut parts = Vec::with_capacity(files.len());
    let mut surface = None;
    for (k, p) in files.iter().enumerate() {
        let pf = format!("{vf}.parts[{k}]");
        let positive = |field: &str, vals: &[f64]| -> Result<(), AssetError> {
            if vals.iter().all(|v| v.is_finite() && *v > 0.0) {
                Ok(())
            } else {
                Err(ctx.err(format!("{pf}.{field}"), vals, "sizes must be positive"))
            }
        };
        let mut shapes = Vec::new();
        if let Some(s) = p.box_ {
            positive("box", &s)?;
            shapes.push(Shape::Box {
                half: [0.5 * s[0], 0.5 * s[1], 0.5 * s[2]],
            });
        }
        if let Some([r, h]) = p.cylinder {
            positive("cylinder", &[r, h])?;
            shapes.push(Shape::Cylinder {
                radius: r,
                half_length: 0.5 * h,
            });
        }
        if let Some([r, l]) = p.capsule {
            positive("capsule", &[r, l])?;
            shapes.push(Shape::Capsule {
                radius: r,
                half_length: 0.5 * l,
            });
        }
        if let Some(r) = p.sphere {
            positive("sphere", &[r])?;
            shapes.push(Shape::Sphere { radius: r });
        }
        if let Some(radii) = p.ellipsoid {
            positive("ellipsoid", &radii)?;
            shapes.push(Shape::Ellipsoid { radii });
        }
        let [shape] = shapes[..] else {
            return Err(ctx.err(
                &pf,
                shapes.len(),
                "a part needs exactly one of box, cylinder, capsule, sphere, ellipsoid",
            ));
        };
        if !p.pos.iter().all(|v| v.is_finite()) {
            return Err(ctx.err(format!("{pf}.pos"), p.pos, "not finite"));
        }
        let color = match (p.color, p.rgb) {
            (Some(s), None) => PartColor::Slot(s),
            (None, Some(rgb)) => {
                check_colors(ctx, &format!("{pf}.rgb"), &[rgb])?;
                PartColor::Fixed(rgb)
            }
            (None, None) => PartColor::Slot(0),
            (Some(s), Some(_)) => {
                return Err(ctx.err(format!("{pf}.color"), s, "give `color` or `rgb`, not both"))
            }
        };
        let quat = p.euler.map_or([1.0, 0.0, 0.0, 0.0], euler_quat);
        if p.surface == Some(true) {
            if surface.is_some() {
                return Err(ctx.err(
                    format!("{pf}.surface"),
                    true,
                    "only one surface part per variant",
                ));
            }
            let flat_top = matches!(shape, Shape::Box { .. } | Shape::Cylinder { .. });
            if !flat_top || p.euler.is_some() {
                return Err(ctx.err(
                    format!("{pf}.surface"),
                    true,
                    "the surface must be an unrotated box or cylinder",
                ));
            }
            surface = Some(k);
        }
        parts.push(PartTemplate {
            shape,
            pos: p.pos,
            quat,
            color,
            collide: p.collide.unwrap_or(true),
        });
    }
    Ok((parts, surface))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A minimal valid library: the 16 targets as one-box surface objects, plus a table that
    /// carries mugs, and `extra` appended.
    fn mini(extra: &str) -> String {
        let mut s = String::from(
            "[materials]\nwall_colors = [[0.9, 0.9, 0.9]]\nfloor_colors = [[0.5, 0.4, 0.3]]\ndoor_colors = [[1, 1, 1]]\n",
        );
        for t in TARGET_CATEGORIES {
            s.push_str(&format!(
                "[category.{t}]\ntarget = true\nplacement = \"surface\"\nrooms = {{ Kitchen = 1 }}\n\
                 [[category.{t}.variant]]\nname = \"a\"\nsplit = \"any\"\npalettes = [[[0.1, 0.2, 0.3]]]\n\
                 parts = [{{ box = [0.1, 0.1, 0.1], pos = [0.5, 0, 0.05] }}]\n"
            ));
        }
        s.push_str(
            "[category.Table]\nplacement = \"floor\"\nrooms = { Kitchen = 2 }\nchildren = { Mug = 0.3 }\n\
             [[category.Table.variant]]\nname = \"t\"\nsplit = \"train\"\nscale = [0.9, 1.1]\npalettes = [[[0.5, 0.3, 0.1]]]\n\
             parts = [{ box = [1.0, 0.6, 0.04], pos = [0, 0, 0.73], surface = true },\n\
             { cylinder = [0.03, 0.71], pos = [0.4, 0.25, 0.355], rgb = [0.1, 0.1, 0.1] }]\n\
             [[category.Table.variant]]\nname = \"t_val\"\nsplit = \"val\"\nlike = \"t\"\npalettes = [[[0.9, 0.9, 0.9]]]\n",
        );
        s.push_str(extra);
        s
    }

    fn invalid_field(text: &str) -> Option<(String, String)> {
        match AssetLibrary::from_toml_str(text, "lib.toml") {
            Err(AssetError::Invalid { field, value, .. }) => Some((field, value)),
            Err(e) => Some(("parse".into(), e.to_string())),
            Ok(_) => None,
        }
    }

    #[test]
    fn minimal_library_loads_and_recentres() {
        let lib = AssetLibrary::from_toml_str(&mini(""), "lib.toml");
        let lib = lib.as_ref().map_err(|e| e.to_string());
        let Ok(lib) = lib else {
            panic!("{lib:?}");
        };
        let mug = lib.category("Mug").map(|c| &c.variants[0]);
        // the box at x = 0.5 is moved to the origin, base stays at 0
        assert_eq!(mug.map(|v| v.parts[0].pos), Some([0.0, 0.0, 0.05]));
        let table = lib.category("Table");
        assert_eq!(table.map(|t| t.variants[0].surface), Some(Some(0)));
        assert_eq!(table.map(|t| t.variants[1].parts.len()), Some(2));
        assert_eq!(
            table.map(|t| t.variants_for(Split::Val, &[PlacementKind::Floor])),
            Some(vec![1])
        );
        assert_eq!(table.map(|t| t.weight(RoomType::Kitchen)), Some(2));
        assert_eq!(
            table.map(|t| t.children[0].category),
            lib.category_index("Mug").map(Some).unwrap_or(None)
        );
    }

    #[test]
    fn errors_name_field_and_value() {
        let cases = [
            ("[rooms.Garage]\nmust_place = []\n", "rooms.Garage", "\"Garage\""),
            ("[rooms.Kitchen]\nmust_place = [{ category = \"Oven\" }]\n", "rooms.Kitchen.must_place[0].category", "\"Oven\""),
            (
                "[rooms.Kitchen]\nmust_place = [{ category = \"Table\", children = [\"Apple\"] }]\n",
                "rooms.Kitchen.must_place[0].children",
                "\"Apple\"",
            ),
            (
                "[category.Lamp]\nplacement = \"wall\"\nrooms = { Attic = 1 }\n[[category.Lamp.variant]]\nname = \"l\"\nsplit = \"any\"\nparts = [{ box = [0.1, 0.1, 0.1], pos = [0, 0, 0.05], rgb = [1, 1, 1] }]\n",
                "category.Lamp.rooms.Attic",
                "\"Attic\"",
            ),
            (
                "[category.Lamp]\nplacement = \"wall\"\nrooms = { Bedroom = 3 }\n[[category.Lamp.variant]]\nname = \"l\"\nsplit = \"any\"\nparts = [{ box = [0.1, 0.1, 0.1], pos = [0, 0, 0.05], rgb = [1, 1, 1] }]\n",
                "category.Lamp.rooms.Bedroom",
                "3",
            ),
            (
                "[category.Lamp]\nplacement = \"wall\"\n[[category.Lamp.variant]]\nname = \"l\"\nsplit = \"any\"\nscale = [1.2, 1.0]\nparts = [{ box = [0.1, 0.1, 0.1], pos = [0, 0, 0.05], rgb = [1, 1, 1] }]\n",
                "category.Lamp.variant[l].scale",
                "[1.2, 1.0]",
            ),
            (
                "[category.Lamp]\nplacement = \"wall\"\n[[category.Lamp.variant]]\nname = \"l\"\nsplit = \"any\"\nparts = [{ box = [0.1, 0.1, 0.5], pos = [0, 0, 0.5], rgb = [1, 1, 1] }]\n",
                "category.Lamp.variant[l].parts",
                "0.25",
            ),
            (
                "[category.Lamp]\nplacement = \"wall\"\n[[category.Lamp.variant]]\nname = \"l\"\nsplit = \"any\"\nparts = [{ box = [0.1, 0.1, 0.1], pos = [0, 0, 0.05], color = 1 }]\npalettes = [[[1, 1, 1]]]\n",
                "category.Lamp.variant[l].parts[0].color",
                "1",
            ),
            (
                "[category.Lamp]\nplacement = \"wall\"\n[[category.Lamp.variant]]\nname = \"l\"\nsplit = \"any\"\nparts = [{ box = [0.1, -0.1, 0.1], pos = [0, 0, 0.05] }]\n",
                "category.Lamp.variant[l].parts[0].box",
                "[0.1, -0.1, 0.1]",
            ),
            (
                "[category.Lamp]\nplacement = \"wall\"\nchildren = { Ghost = 0.5 }\n[[category.Lamp.variant]]\nname = \"l\"\nsplit = \"any\"\nparts = [{ box = [0.1, 0.1, 0.1], pos = [0, 0, 0.05], rgb = [1, 1, 1] }]\n",
                "category.Lamp.children.Ghost",
                "\"Ghost\"",
            ),
            (
                "[category.Lamp]\nplacement = \"wall\"\nchildren = { Mug = 0.5 }\n[[category.Lamp.variant]]\nname = \"l\"\nsplit = \"any\"\nparts = [{ box = [0.1, 0.1, 0.1], pos = [0, 0, 0.05], rgb = [1, 1, 1] }]\n",
                "category.Lamp.variant[l].parts",
                "\"no surface part\"",
            ),
            (
                "[category.Lamp]\ntarget = true\nplacement = \"wall\"\n[[category.Lamp.variant]]\nname = \"l\"\nsplit = \"any\"\nparts = [{ box = [0.1, 0.1, 0.1], pos = [0, 0, 0.05], rgb = [1, 1, 1] }]\n",
                "category.Lamp.target",
                "true",
            ),
        ];
        for (extra, field, value) in cases {
            assert_eq!(
                invalid_field(&mini(extra)),
                Some((field.to_string(), value.to_string())),
                "{extra}"
            );
        }
        // unknown keys and bad split names are parse errors that quote the file
        let e = AssetLibrary::from_toml_str(&mini("[category.Mug.variant.0]\n"), "lib.toml");
        assert!(matches!(e, Err(AssetError::Parse { .. })));
        let bad_split = mini("").replace("split = \"train\"", "split = \"dev\"");
        let e = AssetLibrary::from_toml_str(&bad_split, "lib.toml").map_err(|e| e.to_string());
        assert!(
            e.as_ref()
                .is_err_and(|m| m.starts_with("lib.toml: ") && m.contains("dev")),
            "{e:?}"
        );
        // a missing target
        let no_vase = mini("")
            .replace("[category.Vase]", "[category.Vase2]")
            .replace("category.Vase.", "category.Vase2.");
        assert_eq!(
            invalid_field(&no_vase),
            Some(("category".into(), "\"Vase\"".into()))
        );
        let io = AssetLibrary::from_path("/nonexistent/lib.toml");
        assert!(matches!(io, Err(AssetError::Io { path, .. }) if path == "/nonexistent/lib.toml"));
    }

    #[test]
    fn builtin_library_has_targets_distractors_and_held_out_variants() {
        let lib = AssetLibrary::builtin();
        assert_eq!(lib.origin(), "builtin");
        let targets: Vec<&str> = lib
            .categories()
            .iter()
            .filter(|c| c.target)
            .map(|c| c.name.as_str())
            .collect();
        assert_eq!(targets, TARGET_CATEGORIES.to_vec());
        assert!(lib.categories().len() - targets.len() >= 15);
        let kinds_floor = [PlacementKind::Floor, PlacementKind::Wall];
        for t in TARGET_CATEGORIES {
            let c = lib.category(t).cloned();
            let Some(c) = c else { panic!("{t} missing") };
            for split in [Split::Train, Split::Val, Split::Test] {
                let any_kind = [c.placement];
                assert!(
                    !c.variants_for(split, &any_kind).is_empty(),
                    "{t} has no {split:?} variant"
                );
                // a held-out variant differs from every train variant in shape or colours
                if split != Split::Train {
                    let held: Vec<&Variant> = c
                        .variants
                        .iter()
                        .filter(|v| v.split == VariantSplit::from(split))
                        .collect();
                    assert!(!held.is_empty(), "{t}: no {split:?}-only variant");
                    for v in held {
                        let seen = c
                            .variants
                            .iter()
                            .filter(|o| o.split == VariantSplit::Train)
                            .any(|o| {
                                o.parts == v.parts
                                    && o.palettes.iter().any(|p| v.palettes.contains(p))
                            });
                        assert!(
                            !seen,
                            "{t}/{}: shape and a palette also used in train",
                            v.name
                        );
                    }
                }
            }
            if c.placement != PlacementKind::Surface && c.placement != PlacementKind::Hanging {
                assert!(!c.variants_for(Split::Test, &kinds_floor).is_empty());
            }
        }
        // must-place lists as in ProcTHOR
        let names = |rt: RoomType| -> Vec<&str> {
            lib.must_place(rt)
                .iter()
                .map(|m| lib.category_at(m.category).name.as_str())
                .collect()
        };
        assert_eq!(names(RoomType::Bedroom), vec!["Bed", "Dresser"]);
        assert_eq!(
            names(RoomType::LivingRoom),
            vec!["TVStand", "Sofa", "DiningTable"]
        );
        assert_eq!(names(RoomType::Kitchen), vec!["CounterTop", "Fridge"]);
        assert_eq!(names(RoomType::Bathroom), vec!["Toilet", "Sink"]);
        // part counts stay small and every variant stands on z = 0 with plausible size
        for c in lib.categories() {
            for v in &c.variants {
                assert!((1..=6).contains(&v.parts.len()), "{}/{}", c.name, v.name);
                assert_eq!(v.bounds.min[2], 0.0);
                assert!(
                    v.bounds.max[2] > 0.01 && v.bounds.max[2] < 2.0,
                    "{}/{}",
                    c.name,
                    v.name
                );
            }
        }
        let bed = lib.category("Bed").map(|c| c.variants[0].bounds);
        assert!(bed.is_some_and(|b| b.max[0] - b.min[0] > 1.9 && b.max[1] - b.min[1] > 1.4));
    }
}
