//! A replayed trial as an animated glTF 2.0 binary (`.glb`, written with the `gltf` crate's JSON
//! types and its binary container): the object's mesh and the hand's parts, each a node whose
//! translation and rotation are sampled at the trajectory's rate. MuJoCo's +z up becomes glTF's
//! +y up through one root node. The stages, their boundaries and the contacts per frame go into
//! the scene's `extras`, where viewers that know them (the HTML report) read them.

use std::borrow::Cow;
use std::collections::BTreeMap;
use std::path::Path;

use anyhow::{Context, Result};
use gltf::json;
use json::validation::Checked::Valid;
use json::validation::USize64;

use crate::geometry::mesh::TriMesh;

/// One animated part: its mesh in its own frame, colour, parent, and pose per frame.
pub struct Part {
    pub name: String,
    pub mesh: TriMesh,
    pub colour: [f32; 4],
    /// Index of the part it moves with (its poses are then relative to that part).
    pub parent: Option<usize>,
    /// Translation and rotation (quaternion x, y, z, w) per frame.
    pub poses: Vec<([f32; 3], [f32; 4])>,
}

/// Accumulates the binary chunk, one 4-byte-aligned buffer view per accessor.
struct Writer {
    root: json::Root,
    bin: Vec<u8>,
}

impl Writer {
    fn view(&mut self, bytes: &[u8], target: Option<json::buffer::Target>) -> json::Index<json::buffer::View> {
        let offset = self.bin.len();
        self.bin.extend_from_slice(bytes);
        while !self.bin.len().is_multiple_of(4) {
            self.bin.push(0);
        }
        self.root.push(json::buffer::View {
            buffer: json::Index::new(0),
            byte_length: USize64::from(bytes.len()),
            byte_offset: Some(USize64::from(offset)),
            byte_stride: None,
            extensions: None,
            extras: Default::default(),
            name: None,
            target: target.map(Valid),
        })
    }

    fn accessor(
        &mut self,
        values: &[f32],
        kind: json::accessor::Type,
        width: usize,
        bounds: bool,
        target: Option<json::buffer::Target>,
    ) -> json::Index<json::Accessor> {
        let bytes: Vec<u8> = values.iter().flat_map(|v| v.to_le_bytes()).collect();
        let view = self.view(&bytes, target);
        let (min, max) = if bounds {
            let column = |c: usize, pick: fn(f32, f32) -> f32| values.iter().skip(c).step_by(width).copied().reduce(pick).unwrap_or(0.0);
            let min: Vec<f32> = (0..width).map(|c| column(c, f32::min)).collect();
            let max: Vec<f32> = (0..width).map(|c| column(c, f32::max)).collect();
            (Some(json::Value::from(min)), Some(json::Value::from(max)))
        } else {
            (None, None)
        };
        self.root.push(json::Accessor {
            buffer_view: Some(view),
            byte_offset: Some(USize64(0)),
            count: USize64::from(values.len() / width),
            component_type: Valid(json::accessor::GenericComponentType(json::accessor::ComponentType::F32)),
            extensions: None,
            extras: Default::default(),
            type_: Valid(kind),
            min,
            max,
            name: None,
            normalized: false,
            sparse: None,
        })
    }

    fn indices(&mut self, triangles: &[[u32; 3]]) -> json::Index<json::Accessor> {
        let bytes: Vec<u8> = triangles.iter().flatten().flat_map(|i| i.to_le_bytes()).collect();
        let view = self.view(&bytes, Some(json::buffer::Target::ElementArrayBuffer));
        self.root.push(json::Accessor {
            buffer_view: Some(view),
            byte_offset: Some(USize64(0)),
            count: USize64::from(triangles.len() * 3),
            component_type: Valid(json::accessor::GenericComponentType(json::accessor::ComponentType::U32)),
            extensions: None,
            extras: Default::default(),
            type_: Valid(json::accessor::Type::Scalar),
            min: None,
            max: None,
            name: None,
            normalized: false,
            sparse: None,
        })
    }

    fn mesh(&mut self, part: &Part) -> json::Index<json::Mesh> {
        let positions: Vec<f32> = part.mesh.vertices.iter().flat_map(|v| v.map(|c| c as f32)).collect();
        let positions = self.accessor(&positions, json::accessor::Type::Vec3, 3, true, Some(json::buffer::Target::ArrayBuffer));
        let indices = self.indices(&part.mesh.triangles);
        let material = self.root.push(json::Material {
            pbr_metallic_roughness: json::material::PbrMetallicRoughness {
                base_color_factor: json::material::PbrBaseColorFactor(part.colour),
                metallic_factor: json::material::StrengthFactor(0.0),
                roughness_factor: json::material::StrengthFactor(0.8),
                ..Default::default()
            },
            double_sided: true,
            name: Some(part.name.clone()),
            ..Default::default()
        });
        self.root.push(json::Mesh {
            extensions: None,
            extras: Default::default(),
            name: Some(part.name.clone()),
            primitives: vec![json::mesh::Primitive {
                attributes: BTreeMap::from([(Valid(json::mesh::Semantic::Positions), positions)]),
                extensions: None,
                extras: Default::default(),
                indices: Some(indices),
                material: Some(material),
                mode: Valid(json::mesh::Mode::Triangles),
                targets: None,
            }],
            weights: None,
        })
    }
}

/// Writes `parts` animated over `times` (s) as a `.glb`, with `extras` on the scene.
pub fn write_glb(path: &Path, parts: &[Part], times: &[f64], extras: serde_json::Value) -> Result<()> {
    let mut w = Writer { root: json::Root::default(), bin: Vec::new() };
    let times: Vec<f32> = times.iter().map(|&t| t as f32).collect();
    let input = w.accessor(&times, json::accessor::Type::Scalar, 1, true, None);
    let mut nodes = Vec::new();
    let (mut channels, mut samplers) = (Vec::new(), Vec::new());
    for part in parts {
        let mesh = w.mesh(part);
        let (t0, r0) = part.poses.first().copied().unwrap_or(([0.0; 3], [0.0, 0.0, 0.0, 1.0]));
        let node = w.root.push(json::Node {
            mesh: Some(mesh),
            name: Some(part.name.clone()),
            translation: Some(t0),
            rotation: Some(json::scene::UnitQuaternion(r0)),
            ..Default::default()
        });
        nodes.push(node);
        let translations: Vec<f32> = part.poses.iter().flat_map(|(t, _)| *t).collect();
        let rotations: Vec<f32> = part.poses.iter().flat_map(|(_, r)| *r).collect();
        for (values, kind, width, property) in [
            (translations, json::accessor::Type::Vec3, 3, json::animation::Property::Translation),
            (rotations, json::accessor::Type::Vec4, 4, json::animation::Property::Rotation),
        ] {
            let output = w.accessor(&values, kind, width, false, None);
            samplers.push(json::animation::Sampler {
                extensions: None,
                extras: Default::default(),
                input,
                interpolation: Valid(json::animation::Interpolation::Linear),
                output,
            });
            channels.push(json::animation::Channel {
                sampler: json::Index::new(samplers.len() as u32 - 1),
                target: json::animation::Target { extensions: None, extras: Default::default(), node, path: Valid(property) },
                extensions: None,
                extras: Default::default(),
            });
        }
    }
    // Children under their parents; the rest under the root that turns +z up into +y up.
    let mut top = Vec::new();
    for (part, node) in parts.iter().zip(&nodes) {
        match part.parent {
            Some(p) => w.root.nodes[nodes[p].value()].children.get_or_insert_with(Vec::new).push(*node),
            None => top.push(*node),
        }
    }
    let half = std::f32::consts::FRAC_1_SQRT_2;
    let z_up = w.root.push(json::Node {
        name: Some("z_up".into()),
        rotation: Some(json::scene::UnitQuaternion([-half, 0.0, 0.0, half])),
        children: Some(top),
        ..Default::default()
    });
    w.root.push(json::Animation { extensions: None, extras: Default::default(), channels, name: Some("trial".into()), samplers });
    let extras = serde_json::value::to_raw_value(&extras).context("replay extras")?;
    let scene = w.root.push(json::Scene { extensions: None, extras: Some(extras), name: Some("trial".into()), nodes: vec![z_up] });
    w.root.scene = Some(scene);
    w.root.push(json::Buffer { byte_length: USize64::from(w.bin.len()), extensions: None, extras: Default::default(), name: None, uri: None });
    w.root.asset.generator = Some(format!("mjgrasp {}", crate::VERSION));
    let json_bytes = json::serialize::to_vec(&w.root).context("glTF JSON")?;
    let glb = gltf::binary::Glb {
        header: gltf::binary::Header { magic: *b"glTF", version: 2, length: 0 },
        json: Cow::Owned(json_bytes),
        bin: Some(Cow::Owned(w.bin)),
    };
    let bytes = glb.to_vec().context("glTF binary")?;
    crate::atomic::write_atomic(path, &bytes)
}
