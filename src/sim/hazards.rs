//! What a 2D laser misses, as world-file keys: `hazards:` (low obstacles below the laser plane,
//! glass panes, drops, slow zones) and the floor's materials (`floor:`, `floor_areas:`). The raw
//! YAML is read into [`RawHazard`]/[`RawFloor`] and checked once into [`HazardSpec`]/[`FloorSpec`]
//! (a `WorldError::BadValue` or `UnknownName` naming the key otherwise).
//!
//! ```yaml
//! floor: {material: tile}                       # tile (default) | wood | carpet | concrete
//! floor_areas:                                  # later areas win where they overlap
//!   - {polygon: [[0, 0], [4, 0], [4, 3], [0, 3]], material: concrete, texture: gravel, scale_m: 1.0}
//! hazards:
//!   - {kind: low_obstacle, polygon: [...], height: 0.12, colour: [200, 70, 40]}  # 0.03–0.25 m
//!   - {kind: glass, from: [x, y], to: [x, y], height: 1.5, thickness: 0.015, laser_pass: 0.85, depth_hole: 0.7}
//!   - {kind: drop, polygon: [...], depth: 0.5}                                  # 0.05–3 m
//!   - {kind: slow_zone, polygon: [...], material: rug, safe_speed: 0.2}          # rug | cable | wet
//! ```
//! `texture:` names a shipped photograph (`data/textures/`: `brick`, `grass`, `gravel`), tinted by
//! `colour` and repeated every `scale_m` metres.

use serde::{Deserialize, Serialize};

/// Lowest low obstacle, metres.
pub const LOW_OBSTACLE_MIN_M: f64 = 0.03;
/// Highest low obstacle, metres.
pub const LOW_OBSTACLE_MAX_M: f64 = 0.25;

/// A floor's material (its look when no texture is given).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum FloorMaterial {
    /// 0.5 m grey tiles with grout lines (the default).
    Tile,
    /// Wooden planks.
    Wood,
    /// Fitted carpet.
    Carpet,
    /// Bare concrete.
    Concrete,
}

/// A shipped texture photograph (`data/textures/`, scikit-image's data, see its README).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum TextureName {
    /// `brick.png`.
    Brick,
    /// `grass.png`.
    Grass,
    /// `gravel.png`.
    Gravel,
}

impl TextureName {
    /// Every shipped texture.
    pub const ALL: [TextureName; 3] = [TextureName::Brick, TextureName::Grass, TextureName::Gravel];

    fn parse(s: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|t| t.name() == s)
    }

    /// The name the world file uses (the file stem).
    pub fn name(self) -> &'static str {
        match self {
            TextureName::Brick => "brick",
            TextureName::Grass => "grass",
            TextureName::Gravel => "gravel",
        }
    }

    /// The tint a texture gets when no `colour` is given.
    pub fn default_tint(self) -> [u8; 3] {
        match self {
            TextureName::Brick => [200, 120, 100],
            TextureName::Grass => [130, 180, 100],
            TextureName::Gravel => [185, 175, 160],
        }
    }
}

/// A surface's look: a photograph tinted and tiled, or the material's procedural pattern.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Look {
    /// The photograph, if any.
    pub texture: Option<TextureName>,
    /// Tint (multiplies the grey photograph) or base colour, RGB 0–255; `None` = the default.
    pub colour: Option<[u8; 3]>,
    /// One copy of the photograph covers this many metres (default: 1).
    pub scale_m: f64,
}

/// The floor of the world or of an area of it.
#[derive(Debug, Clone, PartialEq)]
pub struct FloorSpec {
    /// Outline (map frame, metres); `None` for the world's floor.
    pub polygon: Option<Vec<[f64; 2]>>,
    /// Its material.
    pub material: FloorMaterial,
    /// Its look.
    pub look: Look,
}

impl Default for FloorSpec {
    fn default() -> Self {
        Self { polygon: None, material: FloorMaterial::Tile, look: Look { texture: None, colour: None, scale_m: 1.0 } }
    }
}

/// What a slow zone is made of.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SlowMaterial {
    /// A rug: too fast and the base drags it (a "rug" incident).
    Rug,
    /// A cable on the floor: too fast is a bump.
    Cable,
    /// A wet floor: too fast is a slip.
    Wet,
}

/// A checked hazard.
#[derive(Debug, Clone, PartialEq)]
pub enum HazardSpec {
    /// A box below the laser plane: solid, invisible to the laser, seen by the camera.
    LowObstacle {
        /// Outline, metres, map frame.
        polygon: Vec<[f64; 2]>,
        /// Top, metres (`LOW_OBSTACLE_MIN_M`..=`LOW_OBSTACLE_MAX_M`, below `laser.height`).
        height: f64,
        /// Look (default colour: [200, 70, 40]).
        look: Look,
    },
    /// A glass pane from `from` to `to`, standing on the floor: solid; the laser passes with
    /// probability `laser_pass`, the depth camera gets a hole with probability `depth_hole` and
    /// what is behind otherwise; a frame (mullions at the ends, a bottom rail) is opaque.
    Glass {
        /// One end, metres.
        from: [f64; 2],
        /// The other end, metres.
        to: [f64; 2],
        /// Thickness, metres (default: 0.015; 0.005–0.05).
        thickness: f64,
        /// Top, metres (default: 1.5; above `laser.height`).
        height: f64,
        /// Probability that a laser ray passes (default: 0.85).
        laser_pass: f64,
        /// Probability that a depth pixel on the pane is a hole (default: 0.7).
        depth_hole: f64,
    },
    /// The floor falls away inside `polygon` by `depth` (a stair or ledge down).
    Drop {
        /// Outline, metres.
        polygon: Vec<[f64; 2]>,
        /// How far the floor falls, metres (0.05–3).
        depth: f64,
    },
    /// A traversable area with a safe speed: faster is an incident, the robot drives on.
    SlowZone {
        /// Outline, metres.
        polygon: Vec<[f64; 2]>,
        /// What it is.
        material: SlowMaterial,
        /// Fastest safe speed over it, m/s.
        safe_speed: f64,
        /// Look (default: the material's).
        look: Look,
    },
}

impl HazardSpec {
    /// The outline on the floor (a glass pane's is its thickened segment).
    pub fn outline(&self) -> Vec<[f64; 2]> {
        match self {
            HazardSpec::LowObstacle { polygon, .. }
            | HazardSpec::Drop { polygon, .. }
            | HazardSpec::SlowZone { polygon, .. } => polygon.clone(),
            HazardSpec::Glass { from, to, thickness, .. } => pane_outline(*from, *to, *thickness).to_vec(),
        }
    }
}

/// The rectangle of a pane `thickness` thick along `from`–`to`.
pub fn pane_outline(from: [f64; 2], to: [f64; 2], thickness: f64) -> [[f64; 2]; 4] {
    let (dx, dy) = (to[0] - from[0], to[1] - from[1]);
    let len = dx.hypot(dy).max(1e-9);
    let (nx, ny) = (-dy / len * thickness / 2.0, dx / len * thickness / 2.0);
    [[from[0] + nx, from[1] + ny], [to[0] + nx, to[1] + ny], [to[0] - nx, to[1] - ny], [from[0] - nx, from[1] - ny]]
}

/// A hazard as written in the world file (every key of every kind; the kind decides which apply).
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawHazard {
    kind: String,
    #[serde(default)]
    polygon: Option<Vec<[f64; 2]>>,
    #[serde(default)]
    height: Option<f64>,
    #[serde(default)]
    from: Option<[f64; 2]>,
    #[serde(default)]
    to: Option<[f64; 2]>,
    #[serde(default)]
    thickness: Option<f64>,
    #[serde(default)]
    laser_pass: Option<f64>,
    #[serde(default)]
    depth_hole: Option<f64>,
    #[serde(default)]
    depth: Option<f64>,
    #[serde(default)]
    material: Option<String>,
    #[serde(default)]
    safe_speed: Option<f64>,
    #[serde(default)]
    colour: Option<[u8; 3]>,
    #[serde(default)]
    texture: Option<String>,
    #[serde(default)]
    scale_m: Option<f64>,
}

/// A floor (or floor area) as written in the world file.
#[derive(Debug, Clone, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawFloor {
    #[serde(default)]
    polygon: Option<Vec<[f64; 2]>>,
    #[serde(default)]
    material: Option<String>,
    #[serde(default)]
    colour: Option<[u8; 3]>,
    #[serde(default)]
    texture: Option<String>,
    #[serde(default)]
    scale_m: Option<f64>,
}

/// Why a hazard or floor was refused: `(key under the entry, problem)`.
#[derive(Debug, Clone, PartialEq)]
pub(crate) enum SpecProblem {
    /// A value out of range: (key, reason).
    Bad(&'static str, String),
    /// A name not known: (key, name given, the names known).
    Unknown(&'static str, String, &'static str),
}

fn polygon(p: &Option<Vec<[f64; 2]>>) -> Result<Vec<[f64; 2]>, SpecProblem> {
    let Some(p) = p else { return Err(SpecProblem::Bad("polygon", "is required".into())) };
    if p.len() < 3 {
        return Err(SpecProblem::Bad("polygon", format!("needs three points, got {}", p.len())));
    }
    if p.iter().flatten().any(|v| !v.is_finite()) {
        return Err(SpecProblem::Bad("polygon", "must be finite".into()));
    }
    Ok(p.clone())
}

fn look(colour: Option<[u8; 3]>, texture: &Option<String>, scale_m: Option<f64>) -> Result<Look, SpecProblem> {
    let texture = match texture {
        None => None,
        Some(t) => {
            Some(TextureName::parse(t).ok_or(SpecProblem::Unknown("texture", t.clone(), "brick, grass, gravel"))?)
        }
    };
    let scale_m = scale_m.unwrap_or(1.0);
    if !(scale_m.is_finite() && (0.05..=20.0).contains(&scale_m)) {
        return Err(SpecProblem::Bad("scale_m", format!("must be in [0.05, 20] m, got {scale_m}")));
    }
    Ok(Look { texture, colour, scale_m })
}

fn in_range(key: &'static str, v: f64, lo: f64, hi: f64, unit: &str) -> Result<f64, SpecProblem> {
    if v.is_finite() && v >= lo && v <= hi {
        Ok(v)
    } else {
        Err(SpecProblem::Bad(key, format!("must be in [{lo}, {hi}]{unit}, got {v}")))
    }
}

fn required(key: &'static str, v: Option<f64>) -> Result<f64, SpecProblem> {
    v.ok_or(SpecProblem::Bad(key, "is required".into()))
}

impl RawFloor {
    /// The checked floor; `area` requires a polygon (a floor area) or refuses one (the world floor).
    pub(crate) fn check(&self, area: bool) -> Result<FloorSpec, SpecProblem> {
        let material = match self.material.as_deref() {
            None | Some("tile") => FloorMaterial::Tile,
            Some("wood") => FloorMaterial::Wood,
            Some("carpet") => FloorMaterial::Carpet,
            Some("concrete") => FloorMaterial::Concrete,
            Some(m) => return Err(SpecProblem::Unknown("material", m.into(), "tile, wood, carpet, concrete")),
        };
        let polygon = match (area, &self.polygon) {
            (true, p) => Some(polygon(p)?),
            (false, None) => None,
            (false, Some(_)) => {
                return Err(SpecProblem::Bad("polygon", "the world's floor covers everything (use floor_areas)".into()))
            }
        };
        Ok(FloorSpec { polygon, material, look: look(self.colour, &self.texture, self.scale_m)? })
    }
}

impl RawHazard {
    /// The checked hazard, for a laser mounted `laser_height` m above the floor.
    pub(crate) fn check(&self, laser_height: f64) -> Result<HazardSpec, SpecProblem> {
        // Keys that belong to other kinds are refused, so a typo'd kind does not silently lose them.
        let given = |k: &str| match k {
            "polygon" => self.polygon.is_some(),
            "height" => self.height.is_some(),
            "from" => self.from.is_some(),
            "to" => self.to.is_some(),
            "thickness" => self.thickness.is_some(),
            "laser_pass" => self.laser_pass.is_some(),
            "depth_hole" => self.depth_hole.is_some(),
            "depth" => self.depth.is_some(),
            "material" => self.material.is_some(),
            "safe_speed" => self.safe_speed.is_some(),
            "colour" => self.colour.is_some(),
            "texture" => self.texture.is_some(),
            "scale_m" => self.scale_m.is_some(),
            _ => false,
        };
        let foreign = |allowed: &[&'static str]| -> Result<(), SpecProblem> {
            const ALL: [&str; 13] = [
                "polygon",
                "height",
                "from",
                "to",
                "thickness",
                "laser_pass",
                "depth_hole",
                "depth",
                "material",
                "safe_speed",
                "colour",
                "texture",
                "scale_m",
            ];
            match ALL.into_iter().find(|k| given(k) && !allowed.contains(k)) {
                Some(k) => Err(SpecProblem::Bad("kind", format!("`{k}` is not a key of a {}", self.kind))),
                None => Ok(()),
            }
        };
        match self.kind.as_str() {
            "low_obstacle" => {
                foreign(&["polygon", "height", "colour", "texture", "scale_m"])?;
                let height =
                    in_range("height", required("height", self.height)?, LOW_OBSTACLE_MIN_M, LOW_OBSTACLE_MAX_M, " m")?;
                if height >= laser_height {
                    return Err(SpecProblem::Bad(
                        "height",
                        format!(
                            "{height} m is not below the laser plane ({laser_height} m): use a table or an obstacle"
                        ),
                    ));
                }
                Ok(HazardSpec::LowObstacle {
                    polygon: polygon(&self.polygon)?,
                    height,
                    look: look(self.colour, &self.texture, self.scale_m)?,
                })
            }
            "glass" => {
                foreign(&["from", "to", "thickness", "height", "laser_pass", "depth_hole"])?;
                let (Some(from), Some(to)) = (self.from, self.to) else {
                    return Err(SpecProblem::Bad("from", "a pane needs `from` and `to`".into()));
                };
                if from.iter().chain(&to).any(|v| !v.is_finite()) {
                    return Err(SpecProblem::Bad("from", "must be finite".into()));
                }
                if (to[0] - from[0]).hypot(to[1] - from[1]) < 0.1 {
                    return Err(SpecProblem::Bad("to", "a pane must be at least 0.1 m long".into()));
                }
                let height = in_range("height", self.height.unwrap_or(1.5), 0.0, 10.0, " m")?;
                if height <= laser_height {
                    return Err(SpecProblem::Bad(
                        "height",
                        format!("{height} m does not reach the laser plane ({laser_height} m): use a low_obstacle"),
                    ));
                }
                Ok(HazardSpec::Glass {
                    from,
                    to,
                    thickness: in_range("thickness", self.thickness.unwrap_or(0.015), 0.005, 0.05, " m")?,
                    height,
                    laser_pass: in_range("laser_pass", self.laser_pass.unwrap_or(0.85), 0.0, 1.0, "")?,
                    depth_hole: in_range("depth_hole", self.depth_hole.unwrap_or(0.7), 0.0, 1.0, "")?,
                })
            }
            "drop" => {
                foreign(&["polygon", "depth"])?;
                Ok(HazardSpec::Drop {
                    polygon: polygon(&self.polygon)?,
                    depth: in_range("depth", required("depth", self.depth)?, 0.05, 3.0, " m")?,
                })
            }
            "slow_zone" => {
                foreign(&["polygon", "material", "safe_speed", "colour", "texture", "scale_m"])?;
                let material = match self.material.as_deref() {
                    Some("rug") => SlowMaterial::Rug,
                    Some("cable") => SlowMaterial::Cable,
                    Some("wet") => SlowMaterial::Wet,
                    Some(m) => return Err(SpecProblem::Unknown("material", m.into(), "rug, cable, wet")),
                    None => return Err(SpecProblem::Bad("material", "is required (rug, cable, wet)".into())),
                };
                let safe_speed = required("safe_speed", self.safe_speed)?;
                if !(safe_speed.is_finite() && safe_speed > 0.0 && safe_speed <= 5.0) {
                    return Err(SpecProblem::Bad("safe_speed", format!("must be in (0, 5] m/s, got {safe_speed}")));
                }
                Ok(HazardSpec::SlowZone {
                    polygon: polygon(&self.polygon)?,
                    material,
                    safe_speed,
                    look: look(self.colour, &self.texture, self.scale_m)?,
                })
            }
            k => Err(SpecProblem::Unknown("kind", k.into(), "low_obstacle, glass, drop, slow_zone")),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn raw(yaml: &str) -> RawHazard {
        crate::params::from_str(yaml).expect("yaml")
    }

    #[test]
    fn each_kind_is_checked() {
        let sq = "polygon: [[0, 0], [1, 0], [1, 1]]";
        let ok = raw(&format!("{{kind: low_obstacle, {sq}, height: 0.1}}")).check(0.3);
        assert!(matches!(ok, Ok(HazardSpec::LowObstacle { height, .. }) if height == 0.1));
        let bad = |y: &str| raw(y).check(0.3).expect_err(y);
        assert!(matches!(bad("{kind: stairs, depth: 1}"), SpecProblem::Unknown("kind", k, _) if k == "stairs"));
        assert!(matches!(
            bad("{kind: low_obstacle, polygon: [[0, 0], [1, 0]], height: 0.1}"),
            SpecProblem::Bad("polygon", _)
        ));
        assert!(matches!(bad(&format!("{{kind: low_obstacle, {sq}, height: 0.4}}")), SpecProblem::Bad("height", _)));
        assert!(matches!(bad(&format!("{{kind: low_obstacle, {sq}}}")), SpecProblem::Bad("height", _)));
        // a laser mounted at 0.1 m sees a 0.2 m box: not a low obstacle
        assert!(raw(&format!("{{kind: low_obstacle, {sq}, height: 0.2}}")).check(0.1).is_err());
        assert!(matches!(bad(&format!("{{kind: drop, {sq}, depth: 5}}")), SpecProblem::Bad("depth", _)));
        assert!(matches!(bad(&format!("{{kind: drop, {sq}, depth: 0.5, height: 1}}")), SpecProblem::Bad("kind", _)));
        assert!(matches!(bad("{kind: glass, from: [0, 0], to: [0, 0.05]}"), SpecProblem::Bad("to", _)));
        assert!(matches!(
            bad("{kind: glass, from: [0, 0], to: [2, 0], laser_pass: 1.5}"),
            SpecProblem::Bad("laser_pass", _)
        ));
        assert!(matches!(bad("{kind: glass, from: [0, 0], to: [2, 0], height: 0.2}"), SpecProblem::Bad("height", _)));
        let glass = raw("{kind: glass, from: [0, 0], to: [2, 0]}").check(0.3);
        assert!(
            matches!(glass, Ok(HazardSpec::Glass { laser_pass, thickness, .. }) if laser_pass == 0.85 && thickness == 0.015)
        );
        assert!(
            matches!(bad(&format!("{{kind: slow_zone, {sq}, material: ice, safe_speed: 0.2}}")), SpecProblem::Unknown("material", m, _) if m == "ice")
        );
        assert!(matches!(
            bad(&format!("{{kind: slow_zone, {sq}, material: wet, safe_speed: 0}}")),
            SpecProblem::Bad("safe_speed", _)
        ));
        assert!(matches!(
            bad(&format!("{{kind: slow_zone, {sq}, material: rug, safe_speed: 0.2, texture: marble}}")),
            SpecProblem::Unknown("texture", _, _)
        ));
        assert!(crate::params::from_str::<RawHazard>("{kind: drop, depht: 0.5}").is_err(), "unknown keys are refused");
    }

    #[test]
    fn floors_are_checked() {
        let f: RawFloor = crate::params::from_str("{material: wood}").expect("yaml");
        assert_eq!(f.check(false).map(|f| f.material), Ok(FloorMaterial::Wood));
        assert!(f.check(true).is_err(), "an area needs a polygon");
        let f: RawFloor = crate::params::from_str("{material: lava}").expect("yaml");
        assert!(matches!(f.check(false), Err(SpecProblem::Unknown("material", _, _))));
        let f: RawFloor =
            crate::params::from_str("{polygon: [[0, 0], [1, 0], [1, 1]], texture: gravel, scale_m: 2}").expect("yaml");
        assert_eq!(f.check(true).map(|f| f.look.texture), Ok(Some(TextureName::Gravel)));
    }
}
