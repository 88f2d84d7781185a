//! The parameter struct `<Name>Params` and the `from_chain` that fills it from chain
//! data.

use super::Model;
use crate::validate::Role;
use proc_macro2::TokenStream;
use quote::quote;

/// What a parameter stands for, with its unit (the field's doc comment).
pub fn describe(role: &Role, segment_names: &[String], joint_names: &[String]) -> String {
    match role {
        Role::Damping(k) => format!("viscous damping of joint `{}` (N m s/rad)", joint_names[*k]),
        Role::Stiffness(k) => format!("spring stiffness of joint `{}` (N m/rad)", joint_names[*k]),
        Role::Rest(k) => format!(
            "rest angle of the spring of joint `{}`, of the joint's relative angle (rad)",
            joint_names[*k]
        ),
        Role::Gravity => "gravitational acceleration g (m/s^2)".to_string(),
        Role::HipMass => "point mass at the hip (kg)".to_string(),
        Role::FootMass => "point mass at each foot (kg)".to_string(),
        Role::Length(i) => format!("length of segment `{}` (m)", segment_names[*i]),
        Role::Mass(i) => format!("mass of segment `{}` (kg)", segment_names[*i]),
        Role::Com(i) => format!(
            "distance of the centre of mass of segment `{}` from its proximal joint (m)",
            segment_names[*i]
        ),
        Role::ComOffset(i) => format!(
            "offset of the centre of mass of segment `{}` from its axis, perpendicular to it in the plane, positive forward (m)",
            segment_names[*i]
        ),
        Role::InertiaJoint(i) => format!(
            "moment of inertia of segment `{}` about its proximal joint (kg m^2)",
            segment_names[*i]
        ),
        Role::InertiaCm(i) => format!(
            "moment of inertia of segment `{}` about its centre of mass (kg m^2)",
            segment_names[*i]
        ),
    }
}

/// All the quantities a parameter stands for.
pub fn describe_all(roles: &[Role], segment_names: &[String], joint_names: &[String]) -> String {
    roles
        .iter()
        .map(|r| describe(r, segment_names, joint_names))
        .collect::<Vec<_>>()
        .join("; ")
}

/// `pub struct <Name>Params { pub l1: f64, ... }`, each field documented.
pub fn params_struct(model: &Model) -> TokenStream {
    let Model {
        name,
        vis,
        params_name,
        validated,
        ..
    } = model;
    let fields = validated.params.iter().map(|(id, roles)| {
        let doc = describe_all(roles, &model.segment_names, &model.joint_names);
        quote!(#[doc = #doc] pub #id: f64,)
    });
    let doc = format!(
        "Parameters of [`{name}`], SI units; fields are the declaration's parameter names."
    );
    quote! {
        #[doc = #doc]
        #[derive(Clone, Copy, Debug, Default, PartialEq)]
        #[allow(non_snake_case)]
        #vis struct #params_name {
            #(#fields)*
        }
    }
}

/// The field initialisers of `from_chain_and_joints`: each parameter from the quantity
/// it stands for (a joint element the data leaves out is zero), and a conflict if it
/// stands for several that differ (beyond 1e-12 relative).
pub fn from_chain_fields(model: &Model) -> TokenStream {
    let role_value = |role: &Role| -> TokenStream {
        match role {
            Role::Gravity => quote!(chain.gravity),
            Role::Length(i) => quote!(chain.segments[#i].length),
            Role::Mass(i) => quote!(chain.segments[#i].mass),
            Role::Com(i) => quote!(chain.segments[#i].com),
            // Chain data (populations, body-segment tables) puts each centre of mass on
            // its segment's axis.
            Role::ComOffset(_) => quote!(0.0),
            Role::InertiaJoint(i) => quote!(chain.segments[#i].inertia),
            Role::InertiaCm(i) => {
                quote!((chain.segments[#i].inertia - chain.segments[#i].mass * chain.segments[#i].com * chain.segments[#i].com))
            }
            Role::HipMass | Role::FootMass => {
                unreachable!("a chain has no walker masses (declaration::validate)")
            }
            Role::Damping(k) | Role::Stiffness(k) | Role::Rest(k) => {
                let name = &model.joint_names[*k];
                let field = match role {
                    Role::Damping(_) => quote!(damping),
                    Role::Stiffness(_) => quote!(stiffness),
                    _ => quote!(rest),
                };
                quote!(joints.iter().find(|j| j.name == #name).map_or(0.0, |j| j.#field))
            }
        }
    };
    model
        .validated
        .params
        .iter()
        .map(|(id, roles)| {
            let name_str = id.to_string();
            let first = role_value(&roles[0]);
            let checks = roles[1..].iter().map(|r| {
                let other = role_value(r);
                quote! {
                    let other = #other;
                    if (other - value).abs() > 1e-12 * value.abs().max(other.abs()) {
                        return Err(::model_core::__private::ParameterError::Conflict { symbol: #name_str, first: value, second: other });
                    }
                }
            });
            quote!(#id: { let value = #first; #(#checks)* value },)
        })
        .collect()
}
