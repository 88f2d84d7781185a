//! OpenSim's `.osim` model files (OpenSim 4, Seth et al., "OpenSim: Simulating
//! musculoskeletal dynamics and neuromuscular control to study human and animal
//! movement", PLoS Computational Biology 14(7):e1006223, 2018), written from a chain.
//!
//! The chain hangs along -y in the x-y plane with gravity along -y. Each segment is a
//! `Body` whose frame sits at its proximal joint: `mass`, `mass_center` (D, -C, 0) with
//! C along the axis and D = `com_offset` forward along +x, and `inertia` as
//! `Ixx Iyy Izz Ixy Ixz Iyz` about the centre of mass in the body frame. Each joint is
//! a `PinJoint` about the frames' z axis, from the parent's distal end (0, -L, 0), so a
//! positive coordinate turns the segment from -y towards +x: forward, as in limb. The
//! coordinates are relative angles, q_i = theta_i - theta_{i-1}, named after limb's
//! joints, with their ranges (or -pi..pi, unclamped, when the joint has none).

use super::model_numbers::{float, ModelNumbers};
use std::fmt::Write as _;

/// `text` with XML's five special characters escaped.
fn escape(text: &str) -> String {
    let mut s = String::with_capacity(text.len());
    for c in text.chars() {
        match c {
            '&' => s.push_str("&amp;"),
            '<' => s.push_str("&lt;"),
            '>' => s.push_str("&gt;"),
            '"' => s.push_str("&quot;"),
            '\'' => s.push_str("&apos;"),
            c => s.push(c),
        }
    }
    s
}

/// `name` as an OpenSim component's name, which may not hold whitespace, `\\`, `*`, `+`
/// or `/`: each of those written as `_` (`leg with foot` -> `leg_with_foot`).
fn component_name(name: &str) -> String {
    name.chars()
        .map(|c| {
            if c.is_whitespace() || matches!(c, '\\' | '*' | '+' | '/') {
                '_'
            } else {
                c
            }
        })
        .collect()
}

/// The chain as an OpenSim 4 model that `opensim.Model(path)` loads and `initSystem()`
/// accepts. `header` goes into a comment after the XML declaration (`--` written as
/// `- -`, which a comment may not hold). The inertia tensor has limb's moment about the
/// joint axis (z) and, since limb knows no other, the same about x and none about the
/// long axis y: values no planar motion sees.
pub fn write(model: &ModelNumbers, header: &str) -> String {
    let mut s = String::new();
    let _ = writeln!(s, "<?xml version=\"1.0\" encoding=\"UTF-8\" ?>");
    let comment = header.replace("--", "- -");
    let _ = writeln!(s, "<!-- {} -->", comment.trim_end());
    let _ = writeln!(s, "<OpenSimDocument Version=\"40000\">");
    let _ = writeln!(
        s,
        "  <Model name=\"{}\">",
        escape(&component_name(&model.name))
    );
    let _ = writeln!(s, "    <Ground name=\"ground\" />");
    let _ = writeln!(s, "    <gravity>0 {} 0</gravity>", float(-model.gravity));
    let _ = writeln!(s, "    <BodySet name=\"bodyset\">\n      <objects>");
    for seg in &model.segments {
        let i_cm = seg.inertia_cm();
        let _ = writeln!(s, "        <Body name=\"{}\">", escape(&seg.name));
        let _ = writeln!(s, "          <mass>{}</mass>", float(seg.mass));
        let _ = writeln!(
            s,
            "          <mass_center>{} {} 0</mass_center>",
            float(seg.com_offset),
            float(-seg.com)
        );
        let _ = writeln!(
            s,
            "          <inertia>{} 0 {} 0 0 0</inertia>",
            float(i_cm),
            float(i_cm)
        );
        let _ = writeln!(s, "        </Body>");
    }
    let _ = writeln!(s, "      </objects>\n      <groups />\n    </BodySet>");
    let _ = writeln!(s, "    <JointSet name=\"jointset\">\n      <objects>");
    for (i, seg) in model.segments.iter().enumerate() {
        let joint = escape(&model.joint_name(i));
        let child = escape(&seg.name);
        let (parent, parent_path, drop) = match i {
            0 => ("ground".to_string(), "/ground".to_string(), 0.0),
            _ => {
                let p = &model.segments[i - 1];
                let name = escape(&p.name);
                (name.clone(), format!("/bodyset/{name}"), p.length)
            }
        };
        let (lo, hi) = model
            .joints
            .iter()
            .find(|j| j.segment == i)
            .and_then(|j| j.range)
            .unwrap_or((-std::f64::consts::PI, std::f64::consts::PI));
        let _ = writeln!(s, "        <PinJoint name=\"{joint}\">");
        let _ = writeln!(
            s,
            "          <socket_parent_frame>{parent}_offset</socket_parent_frame>"
        );
        let _ = writeln!(
            s,
            "          <socket_child_frame>{child}_offset</socket_child_frame>"
        );
        let _ = writeln!(s, "          <coordinates>");
        let _ = writeln!(s, "            <Coordinate name=\"{joint}\">");
        let _ = writeln!(s, "              <default_value>0</default_value>");
        let _ = writeln!(
            s,
            "              <range>{} {}</range>",
            float(lo),
            float(hi)
        );
        let _ = writeln!(s, "              <clamped>false</clamped>");
        let _ = writeln!(s, "              <locked>false</locked>");
        let _ = writeln!(s, "            </Coordinate>");
        let _ = writeln!(s, "          </coordinates>");
        let _ = writeln!(s, "          <frames>");
        for (name, path, y) in [
            (parent.as_str(), parent_path.as_str(), -drop),
            (child.as_str(), &*format!("/bodyset/{child}"), 0.0),
        ] {
            let _ = writeln!(
                s,
                "            <PhysicalOffsetFrame name=\"{name}_offset\">"
            );
            let _ = writeln!(s, "              <socket_parent>{path}</socket_parent>");
            let _ = writeln!(
                s,
                "              <translation>0 {} 0</translation>",
                float(y)
            );
            let _ = writeln!(s, "              <orientation>0 0 0</orientation>");
            let _ = writeln!(s, "            </PhysicalOffsetFrame>");
        }
        let _ = writeln!(s, "          </frames>");
        let _ = writeln!(s, "        </PinJoint>");
    }
    let _ = writeln!(s, "      </objects>\n      <groups />\n    </JointSet>");
    let _ = writeln!(s, "  </Model>\n</OpenSimDocument>");
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_are_escaped() {
        assert_eq!(escape("a<b & \"c\""), "a&lt;b &amp; &quot;c&quot;");
        assert_eq!(component_name("leg with foot/2"), "leg_with_foot_2");
    }
}
