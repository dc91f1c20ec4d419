//! Where everything sits in the driveline (docs/model.md §2–3): the bodies along the
//! chain, the elements joining them, and the state vector.
//!
//! The state holds the deflection of each element, in element order, then the
//! speed of each body, in body order. This table is the one place that says
//! which element joins which bodies; the equations of motion, the linear model
//! and the outputs all read it.

/// Bodies, engine to wheels.
pub const N_BODIES: usize = 7;
pub const ENGINE: usize = 0;
pub const CLUTCH_HUB: usize = 1;
pub const INPUT_SHAFT: usize = 2;
pub const OUTPUT_SHAFT_A: usize = 3;
pub const OUTPUT_SHAFT_B: usize = 4;
pub const DIFFERENTIAL: usize = 5;
pub const WHEELS: usize = 6;

/// How a body is named in variable names, and what it is.
#[derive(Clone, Copy, Debug)]
pub struct Naming {
    pub name: &'static str,
    pub noun: &'static str,
}

/// Body names, in body order.
pub const BODY_NAMES: [Naming; N_BODIES] = [
    Naming { name: "engine", noun: "engine + flywheel" },
    Naming { name: "clutchHub", noun: "clutch hub" },
    Naming { name: "inputShaft", noun: "input shaft" },
    Naming { name: "outputShaftA", noun: "output shaft (3rd-gear part)" },
    Naming { name: "outputShaftB", noun: "output shaft (pinion part)" },
    Naming { name: "differential", noun: "differential (final-drive wheel)" },
    Naming { name: "wheels", noun: "wheels + vehicle" },
];

/// The two bodies an element joins. Its coordinate grows when the driving body
/// turns ahead of the driven one, and its load drives the driven body and
/// holds back the driving one.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Joint {
    pub driving: usize,
    pub driven: usize,
    /// The bodies meet at a gear mesh: the element's arms are the wheels' base
    /// radii. Otherwise they are coaxial and its arms are 1, which the
    /// equations of motion use without multiplying.
    pub mesh: bool,
}

/// Elements, in order along the chain from the engine to the wheels:
/// deflection `e` is state `e`.
pub const N_ELEMENTS: usize = 6;
pub const ELEMENTS: [Joint; N_ELEMENTS] = [
    // clutch damper, d_C = th_EF - th_C
    Joint { driving: ENGINE, driven: CLUTCH_HUB, mesh: false },
    // input hub spline, d_IS = th_C - th_IS
    Joint { driving: CLUTCH_HUB, driven: INPUT_SHAFT, mesh: false },
    // 3rd gear, x_G = R_3I th_IS - R_3O th_OSa
    Joint { driving: INPUT_SHAFT, driven: OUTPUT_SHAFT_A, mesh: true },
    // output shaft, d_OS = th_OSa - th_OSb
    Joint { driving: OUTPUT_SHAFT_A, driven: OUTPUT_SHAFT_B, mesh: false },
    // final drive, x_D = R_FD th_OSb - R_DF th_DF
    Joint { driving: OUTPUT_SHAFT_B, driven: DIFFERENTIAL, mesh: true },
    // drive-shaft spline and half-shafts, d_DS = th_DF - th_WV
    Joint { driving: DIFFERENTIAL, driven: WHEELS, mesh: false },
];
pub const CLUTCH: usize = 0;
pub const OUTPUT_SHAFT: usize = 3;

/// What each element's coordinate is, in words and in the bodies' angles.
pub const ELEMENT_COORDINATES: [Coordinate; N_ELEMENTS] = [
    Coordinate { noun: "clutch damper deflection", definition: "theta_EF - theta_C" },
    Coordinate { noun: "hub-spline displacement", definition: "theta_C - theta_IS" },
    Coordinate { noun: "3rd-gear mesh displacement", definition: "R_3I theta_IS - R_3O theta_OSa" },
    Coordinate { noun: "output shaft twist", definition: "theta_OSa - theta_OSb" },
    Coordinate { noun: "final-drive mesh displacement", definition: "R_FD theta_OSb - R_DF theta_DF" },
    Coordinate { noun: "drive-shaft displacement", definition: "theta_DF - theta_WV" },
];

#[derive(Clone, Copy, Debug)]
pub struct Coordinate {
    pub noun: &'static str,
    pub definition: &'static str,
}

/// Which kind an element is, and its place among its kind.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Kind {
    Clutch,
    Shaft(usize),
    Lash(usize),
}

/// The kind of element `e` (the layout's check below makes it unique).
pub const fn kind(e: usize) -> Kind {
    if e == CLUTCH {
        return Kind::Clutch;
    }
    let mut i = 0;
    while i < N_SHAFTS {
        if SHAFT_ELEMENTS[i] == e {
            return Kind::Shaft(i);
        }
        i += 1;
    }
    i = 0;
    while i < N_LASHES {
        if LASH_ELEMENTS[i] == e {
            return Kind::Lash(i);
        }
        i += 1;
    }
    panic!("an element of no kind")
}

/// Shafts without lash, and the element each one is.
pub const N_SHAFTS: usize = 1;
pub const SHAFT_ELEMENTS: [usize; N_SHAFTS] = [OUTPUT_SHAFT];
pub const SHAFT_NAMES: [&str; N_SHAFTS] = ["outputShaft"];

/// Lash elements, in order along the chain, and the element each one is.
pub const N_LASHES: usize = 4;
pub const LASH_NAMES: [&str; N_LASHES] = ["inputSpline", "gear3", "finalDrive", "driveShaft"];
pub const INPUT_SPLINE: usize = 0;
pub const GEAR3: usize = 1;
pub const FINAL_DRIVE: usize = 2;
pub const DRIVE_SHAFT: usize = 3;
pub const LASH_ELEMENTS: [usize; N_LASHES] = [1, 2, 4, 5];
/// What each lash is, in words.
pub const LASH_NOUNS: [&str; N_LASHES] = ["hub spline", "3rd gear", "final drive", "drive-shaft spline"];

/// Bodies the transaxle drags T_D1, T_D2, T_D3 act on.
pub const N_DRAGS: usize = 3;
pub const DRAG_BODIES: [usize; N_DRAGS] = [INPUT_SHAFT, OUTPUT_SHAFT_B, DIFFERENTIAL];

/// Where the inputs act: the engine torque on the engine, the extra road drag
/// on the wheels. The clutch's friction passes the engine torque on to the
/// body it drives while it sticks.
pub const ENGINE_TORQUE_BODY: usize = ENGINE;
pub const ROAD_DRAG_BODY: usize = WHEELS;

/// The elastic modes of the linearised chain: one per body but the rigid one.
pub const N_ELASTIC_MODES: usize = N_BODIES - 1;

pub const N_STATES: usize = N_ELEMENTS + N_BODIES;
/// Index of the first speed in the state.
pub const SPEED: usize = N_ELEMENTS;

const _: () = {
    // A chain from the engine to the wheels (the quasi-static start walks it):
    // each element starts at the body where the one before it ends.
    assert!(ELEMENTS[0].driving == ENGINE && ELEMENTS[N_ELEMENTS - 1].driven == WHEELS);
    assert!(N_BODIES == N_ELEMENTS + 1);
    let mut e = 1;
    while e < N_ELEMENTS {
        assert!(ELEMENTS[e].driving == ELEMENTS[e - 1].driven && ELEMENTS[e].driving != ELEMENTS[e].driven);
        e += 1;
    }
    // Each element is of one kind: the clutch, a shaft or a lash.
    let mut kinds = [0; N_ELEMENTS];
    kinds[CLUTCH] += 1;
    let mut i = 0;
    while i < N_SHAFTS {
        kinds[SHAFT_ELEMENTS[i]] += 1;
        i += 1;
    }
    i = 0;
    while i < N_LASHES {
        kinds[LASH_ELEMENTS[i]] += 1;
        i += 1;
    }
    e = 0;
    while e < N_ELEMENTS {
        assert!(kinds[e] == 1);
        e += 1;
    }
    // The clutch joins the engine to the hub: its friction is where the
    // engine torque reaches a second body while it sticks.
    assert!(ELEMENTS[CLUTCH].driving == ENGINE_TORQUE_BODY);
};

/// How an element's coordinate follows its two bodies,
/// `x = driving · th_driving − driven · th_driven`, and so how its load acts on
/// them: with arm `driving` against the driving body, `driven` on the driven
/// one. Base radii for a gear pair (x in m along the line of action, load a
/// force), 1 for a shaft or spline (x in rad, load a torque).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Arms {
    pub driving: f64,
    pub driven: f64,
}

impl Arms {
    pub const COAXIAL: Arms = Arms { driving: 1.0, driven: 1.0 };

    /// Rate of the coordinate from the two body speeds.
    #[inline(always)]
    pub fn rate(&self, w_driving: f64, w_driven: f64) -> f64 {
        self.driving * w_driving - self.driven * w_driven
    }
}
