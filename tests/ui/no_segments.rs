use model_core::limb_model;

limb_model! {
    pub Leg {
        gravity: g;
    }
}

fn main() {}
