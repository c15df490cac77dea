//! [`Model`]: an owned, compiled `mjModel`.

use std::ffi::{CStr, CString, c_char, c_int};
use std::path::Path;
use std::ptr::NonNull;

use super::{MjError, handlers, sys};

/// Object kinds that can be looked up by name.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ObjKind {
    /// A body (`<body>`; id 0 is the world).
    Body,
    /// A joint.
    Joint,
    /// A site.
    Site,
    /// An actuator.
    Actuator,
    /// A sensor.
    Sensor,
    /// A geom.
    Geom,
    /// An equality constraint.
    Equality,
    /// A tendon.
    Tendon,
}

impl ObjKind {
    pub(super) fn raw(self) -> c_int {
        (match self {
            ObjKind::Body => sys::mjOBJ_BODY,
            ObjKind::Joint => sys::mjOBJ_JOINT,
            ObjKind::Site => sys::mjOBJ_SITE,
            ObjKind::Actuator => sys::mjOBJ_ACTUATOR,
            ObjKind::Sensor => sys::mjOBJ_SENSOR,
            ObjKind::Geom => sys::mjOBJ_GEOM,
            ObjKind::Equality => sys::mjOBJ_EQUALITY,
            ObjKind::Tendon => sys::mjOBJ_TENDON,
        }) as c_int
    }

    /// Lower-case name used in messages.
    pub fn label(self) -> &'static str {
        match self {
            ObjKind::Body => "body",
            ObjKind::Joint => "joint",
            ObjKind::Site => "site",
            ObjKind::Actuator => "actuator",
            ObjKind::Sensor => "sensor",
            ObjKind::Geom => "geom",
            ObjKind::Equality => "equality",
            ObjKind::Tendon => "tendon",
        }
    }
}

/// MuJoCo joint types (`mjtJoint`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum JointKind {
    /// 6-DOF free joint.
    Free,
    /// 3-DOF ball joint.
    Ball,
    /// Prismatic joint.
    Slide,
    /// Revolute joint.
    Hinge,
}

impl JointKind {
    /// Lower-case MJCF keyword.
    pub fn label(self) -> &'static str {
        match self {
            JointKind::Free => "free",
            JointKind::Ball => "ball",
            JointKind::Slide => "slide",
            JointKind::Hinge => "hinge",
        }
    }
}

/// Numerical integrators of MuJoCo 2.2 (`mjtIntegrator`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Integrator {
    /// Semi-implicit Euler (MuJoCo's default).
    Euler,
    /// Fourth-order Runge-Kutta.
    Rk4,
    /// Implicit in velocity.
    Implicit,
}

impl Integrator {
    /// Name as written in MJCF (`Euler`, `RK4`, `implicit`).
    pub fn label(self) -> &'static str {
        match self {
            Integrator::Euler => "Euler",
            Integrator::Rk4 => "RK4",
            Integrator::Implicit => "implicit",
        }
    }
}

/// An owned, compiled MuJoCo model.
#[derive(Debug)]
pub struct Model {
    raw: NonNull<sys::mjModel>,
}

// SAFETY: `Model` owns its `mjModel` exclusively; MuJoCo never mutates a model through the
// `const mjModel*` its simulation functions take, and every method that mutates it takes
// `&mut self`. Moving it to another thread or sharing `&Model` between threads is therefore safe.
unsafe impl Send for Model {}
// SAFETY: see the `Send` impl: shared access is read-only.
unsafe impl Sync for Model {}

impl Drop for Model {
    fn drop(&mut self) {
        // SAFETY: `raw` came from `mj_loadXML`, is owned by this value alone and is freed once.
        unsafe { sys::mj_deleteModel(self.raw.as_ptr()) }
    }
}

pub(super) fn version_string() -> String {
    // SAFETY: `mj_versionString` returns a pointer to a static NUL-terminated string.
    unsafe { CStr::from_ptr(sys::mj_versionString()) }
        .to_string_lossy()
        .into_owned()
}

fn check_version() -> Result<(), MjError> {
    // SAFETY: `mj_version` has no preconditions.
    let library = unsafe { sys::mj_version() };
    let header = sys::mjVERSION_HEADER as i32;
    if library != header {
        return Err(MjError::VersionMismatch { library, header });
    }
    Ok(())
}

/// Size of the error buffer handed to the loader.
const ERR_LEN: usize = 1000;

fn load(path: &CStr, vfs: *const sys::mjVFS, source_name: &str) -> Result<Model, MjError> {
    check_version()?;
    handlers::install();
    let mut err: [c_char; ERR_LEN] = [0; ERR_LEN];
    // SAFETY: `path` is NUL-terminated, `vfs` is null or a VFS initialised by the caller, and
    // `err` is a writable buffer of the length passed. Parse errors never reach `mju_error`
    // (the loader catches them internally), so this call does not unwind.
    let raw = unsafe { sys::mj_loadXML(path.as_ptr(), vfs, err.as_mut_ptr(), ERR_LEN as c_int) };
    // SAFETY: the loader NUL-terminates `err` (it was zeroed, so it is terminated in any case).
    let text = unsafe { CStr::from_ptr(err.as_ptr()) }
        .to_string_lossy()
        .lines()
        .map(str::trim)
        .filter(|l| !l.is_empty())
        .collect::<Vec<_>>()
        .join(" | ");
    match NonNull::new(raw) {
        Some(raw) => Ok(Model { raw }),
        None => Err(MjError::Load {
            source_name: source_name.to_string(),
            message: if text.is_empty() {
                "MuJoCo returned no model and no message".to_string()
            } else {
                match load_hint(&text) {
                    Some(hint) => format!("{text}; {hint}"),
                    None => text,
                }
            },
        }),
    }
}

/// What MuJoCo expected, for loader messages that only say what went wrong: its XML-level
/// errors name the TinyXML error code and line but not what a valid file looks like.
fn load_hint(text: &str) -> Option<&'static str> {
    if text.contains("XML_ERROR_EMPTY_DOCUMENT") {
        Some("expected an MJCF document (XML with a <mujoco> root element), found no XML element")
    } else if text.starts_with("XML parse error") {
        Some("expected well-formed XML (an MJCF document with a <mujoco> root element)")
    } else if text.contains("Unrecognized XML model type") {
        Some("expected a <mujoco> (MJCF) or <robot> (URDF) root element")
    } else {
        None
    }
}

/// Compiles `xml` through MuJoCo's virtual file system, handing the loader `name` (whose
/// directory, if any, is where MuJoCo looks for included and asset files on disk).
fn load_vfs(xml: &str, name: &str, source_name: &str) -> Result<Model, MjError> {
    let load_err = |message: String| MjError::Load {
        source_name: source_name.to_string(),
        message,
    };
    let size = c_int::try_from(xml.len())
        .map_err(|_| load_err("document larger than 2 GiB".to_string()))?;
    let cname =
        CString::new(name).map_err(|_| load_err("the name contains a NUL byte".to_string()))?;
    // mjVFS is ~2 MB: keep it on the heap.
    let mut vfs: Box<std::mem::MaybeUninit<sys::mjVFS>> = Box::new_uninit();
    // SAFETY: `mj_defaultVFS` fully initialises the struct it is given.
    unsafe { sys::mj_defaultVFS(vfs.as_mut_ptr()) };
    // SAFETY: initialised just above.
    let mut vfs: Box<sys::mjVFS> = unsafe { vfs.assume_init() };
    // SAFETY: `vfs` is an initialised VFS and `cname` is NUL-terminated.
    let rc = unsafe { sys::mj_makeEmptyFileVFS(&mut *vfs, cname.as_ptr(), size) };
    if rc != 0 {
        // SAFETY: the VFS is initialised; deleting frees whatever it allocated.
        unsafe { sys::mj_deleteVFS(&mut *vfs) };
        return Err(load_err(format!(
            "MuJoCo's VFS refused the file (code {rc})"
        )));
    }
    // SAFETY: `mj_findFileVFS` only reads the initialised VFS.
    let idx = unsafe { sys::mj_findFileVFS(&*vfs, cname.as_ptr()) };
    let result = if idx < 0 {
        Err(load_err("MuJoCo's VFS lost the file".to_string()))
    } else {
        let dst = vfs.filedata[idx as usize] as *mut u8;
        // SAFETY: `mj_makeEmptyFileVFS` allocated `size` = `xml.len()` bytes at `dst`, and
        // the regions cannot overlap (one is ours, one is MuJoCo's fresh allocation).
        unsafe { std::ptr::copy_nonoverlapping(xml.as_ptr(), dst, xml.len()) };
        load(&cname, &*vfs, source_name)
    };
    // SAFETY: frees the buffers allocated by `mj_makeEmptyFileVFS`; the model does not keep
    // references into the VFS after loading.
    unsafe { sys::mj_deleteVFS(&mut *vfs) };
    result
}

impl Model {
    /// Loads and compiles an MJCF file.
    ///
    /// # Errors
    /// [`MjError::Load`] with MuJoCo's own message (which names the line or object), or
    /// [`MjError::VersionMismatch`].
    pub fn from_xml(path: impl AsRef<Path>) -> Result<Model, MjError> {
        let path = path.as_ref();
        let shown = path.display().to_string();
        // Checked without opening the file: a FIFO would block the open.
        match std::fs::metadata(path) {
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
                return Err(MjError::Load {
                    source_name: shown,
                    message: "file not found".to_string(),
                });
            }
            Ok(m) if !m.is_file() => {
                return Err(MjError::Load {
                    source_name: shown,
                    message:
                        "not a regular file (a directory, FIFO or device); expected an MJCF file"
                            .to_string(),
                });
            }
            _ => {}
        }
        // MuJoCo would say FILE_NOT_FOUND of a file it cannot read; give the OS's reason.
        let bytes = std::fs::read(path).map_err(|e| MjError::Load {
            source_name: shown.clone(),
            message: format!("cannot read the file: {e}"),
        })?;
        // MuJoCo reports an empty file as a TinyXML error code on "line 0"; say it plainly.
        if bytes.iter().all(u8::is_ascii_whitespace) {
            return Err(MjError::Load {
                source_name: shown,
                message: "the file is empty; expected an MJCF document (XML with a <mujoco> root \
                          element)"
                    .to_string(),
            });
        }
        let c = CString::new(path.as_os_str().as_encoded_bytes()).map_err(|_| MjError::Load {
            source_name: shown.clone(),
            message: "path contains a NUL byte".to_string(),
        })?;
        load(&c, std::ptr::null(), &shown)
    }

    /// Compiles an MJCF document held in memory, through MuJoCo's virtual file system. The
    /// document must not include other files.
    ///
    /// # Errors
    /// As [`Model::from_xml`].
    pub fn from_xml_str(xml: &str) -> Result<Model, MjError> {
        load_vfs(xml, "model.xml", "<in-memory MJCF>")
    }

    /// Compiles an MJCF document held in memory as if it were the file `path`: MuJoCo resolves
    /// `<include file>`, mesh and texture paths relative to `path`'s directory, on disk, as it
    /// would for the file itself. Used to compile an edited copy of a user's file (see
    /// [`crate::mjcf::load_with_tip_body`]) without writing anything next to it.
    ///
    /// The document is served from MuJoCo's virtual file system, which matches files by their
    /// name without the directory (2.2.2 strips paths on both insert and lookup); it is stored
    /// under `<file name>.cosim-in-memory.xml`, so no included file can be mistaken for it.
    ///
    /// # Errors
    /// As [`Model::from_xml`]; `path` names the model in messages.
    pub fn from_xml_str_as(xml: &str, path: &Path) -> Result<Model, MjError> {
        let shown = path.display().to_string();
        let file = path
            .file_name()
            .map_or_else(|| "model".into(), |f| f.to_string_lossy().into_owned());
        let vfs_path = path.with_file_name(format!("{file}.cosim-in-memory.xml"));
        let vfs_name = vfs_path.to_str().ok_or_else(|| MjError::Load {
            source_name: shown.clone(),
            message: "the path is not valid UTF-8".to_string(),
        })?;
        load_vfs(xml, vfs_name, &shown)
    }

    pub(super) fn raw(&self) -> *const sys::mjModel {
        self.raw.as_ptr()
    }

    fn m(&self) -> &sys::mjModel {
        // SAFETY: `raw` is a valid model for the lifetime of `self`.
        unsafe { self.raw.as_ref() }
    }

    fn m_mut(&mut self) -> &mut sys::mjModel {
        // SAFETY: `raw` is valid and `&mut self` guarantees exclusive access.
        unsafe { self.raw.as_mut() }
    }

    /// Number of generalized coordinates.
    pub fn nq(&self) -> usize {
        self.m().nq as usize
    }
    /// Number of degrees of freedom.
    pub fn nv(&self) -> usize {
        self.m().nv as usize
    }
    /// Number of actuators.
    pub fn nu(&self) -> usize {
        self.m().nu as usize
    }
    /// Number of bodies, including the world (id 0).
    pub fn nbody(&self) -> usize {
        self.m().nbody as usize
    }
    /// Number of joints.
    pub fn njnt(&self) -> usize {
        self.m().njnt as usize
    }
    /// Number of sites.
    pub fn nsite(&self) -> usize {
        self.m().nsite as usize
    }
    /// Number of geoms.
    pub fn ngeom(&self) -> usize {
        self.m().ngeom as usize
    }
    /// Number of equality constraints.
    pub fn neq(&self) -> usize {
        self.m().neq as usize
    }
    /// Number of tendons.
    pub fn ntendon(&self) -> usize {
        self.m().ntendon as usize
    }
    /// Number of explicit contact pairs (`<contact><pair>`).
    pub fn npair(&self) -> usize {
        self.m().npair as usize
    }
    /// Number of excluded body pairs (`<contact><exclude>`).
    pub fn nexclude(&self) -> usize {
        self.m().nexclude as usize
    }
    /// Number of sensors.
    pub fn nsensor(&self) -> usize {
        self.m().nsensor as usize
    }
    /// Length of `sensordata`.
    pub fn nsensordata(&self) -> usize {
        self.m().nsensordata as usize
    }
    /// Number of keyframes.
    pub fn nkey(&self) -> usize {
        self.m().nkey as usize
    }

    /// Joint positions of keyframe `key` (`nq` values); `None` if there is no such keyframe.
    pub fn key_qpos(&self, key: usize) -> Option<&[f64]> {
        if key >= self.nkey() {
            return None;
        }
        let nq = self.nq();
        // SAFETY: MuJoCo allocates `key_qpos` as nkey × nq doubles; `key < nkey` (checked), so
        // the row `key * nq .. key * nq + nq` is inside it, and it lives as long as the model
        // borrowed here.
        Some(unsafe { std::slice::from_raw_parts(self.m().key_qpos.add(key * nq), nq) })
    }

    /// Physics time step (s).
    pub fn timestep(&self) -> f64 {
        self.m().opt.timestep
    }
    /// Sets the physics time step (s).
    pub fn set_timestep(&mut self, dt: f64) {
        self.m_mut().opt.timestep = dt;
    }
    /// Gravity vector (m/s², world frame).
    pub fn gravity(&self) -> [f64; 3] {
        self.m().opt.gravity
    }
    /// Sets the gravity vector (m/s², world frame).
    pub fn set_gravity(&mut self, g: [f64; 3]) {
        self.m_mut().opt.gravity = g;
    }
    /// Density of the medium (kg/m³; 0: no fluid forces), `opt.density`.
    pub fn density(&self) -> f64 {
        self.m().opt.density
    }
    /// Viscosity of the medium (Pa s; 0: none), `opt.viscosity`.
    pub fn viscosity(&self) -> f64 {
        self.m().opt.viscosity
    }
    /// Wind velocity of the medium (m/s, world frame), `opt.wind`.
    pub fn wind(&self) -> [f64; 3] {
        self.m().opt.wind
    }
    /// Whether `opt.disableflags` leaves `flag` on, by its MJCF `<flag>` name (2.2.2's
    /// `mjtDisableBit`): `"constraint"`, `"equality"`, `"frictionloss"`, `"limit"`,
    /// `"contact"`, `"passive"`, `"gravity"`, `"clampctrl"`, `"warmstart"`,
    /// `"filterparent"`, `"actuation"`, `"refsafe"` or `"sensor"` (any other name: true).
    /// A constraint kind (equality, frictionloss, limit, contact) also needs `"constraint"`:
    /// see [`Model::constraint_enabled`].
    pub fn enabled(&self, flag: &str) -> bool {
        disable_bit(flag).is_none_or(|bit| self.m().opt.disableflags & bit == 0)
    }
    /// Turns `flag` (a name [`Model::enabled`] knows) on or off in `opt.disableflags`, in
    /// memory, as `<flag NAME="enable|disable"/>` would. Returns false (and changes nothing)
    /// for a name that is not one of 2.2.2's disable flags.
    pub fn set_enabled(&mut self, flag: &str, on: bool) -> bool {
        let Some(bit) = disable_bit(flag) else {
            return false;
        };
        let m = self.m_mut();
        if on {
            m.opt.disableflags &= !bit;
        } else {
            m.opt.disableflags |= bit;
        }
        true
    }
    /// Whether MuJoCo builds constraints of `kind` (`"equality"`, `"frictionloss"`,
    /// `"limit"`, `"contact"`): its own flag and the whole solver's (`"constraint"`) are on.
    pub fn constraint_enabled(&self, kind: &str) -> bool {
        self.enabled("constraint") && self.enabled(kind)
    }
    /// The gravity MuJoCo applies (m/s², world frame): `opt.gravity`, or zero with
    /// `<flag gravity="disable"/>`.
    pub fn applied_gravity(&self) -> [f64; 3] {
        if self.enabled("gravity") {
            self.gravity()
        } else {
            [0.0; 3]
        }
    }
    /// The integrator `mj_step` uses.
    pub fn integrator(&self) -> Integrator {
        match self.m().opt.integrator as u32 {
            sys::mjINT_RK4 => Integrator::Rk4,
            sys::mjINT_IMPLICIT => Integrator::Implicit,
            _ => Integrator::Euler,
        }
    }
    /// Selects the integrator `mj_step` uses.
    pub fn set_integrator(&mut self, i: Integrator) {
        self.m_mut().opt.integrator = match i {
            Integrator::Euler => sys::mjINT_EULER,
            Integrator::Rk4 => sys::mjINT_RK4,
            Integrator::Implicit => sys::mjINT_IMPLICIT,
        } as c_int;
    }

    /// Size of the MuJoCo stack, in mjtNums, that each [`Data`](super::Data) made from this
    /// model gets (`<size nstack>`, `mjModel::nstack`).
    pub fn stack_size(&self) -> usize {
        usize::try_from(self.m().nstack).unwrap_or(0)
    }

    /// Sets the MuJoCo stack size (mjtNums) of data made from this model from now on (no data
    /// can exist while the model is borrowed mutably, so all data alive at once share one
    /// size). `<size nstack>` cannot go as low: the compiler runs the engine on a temporary
    /// data of that size and fails below a minimum (114 for `models/planar3.xml`), while single
    /// calls may need much less. A stack too small for a call is never a memory error: MuJoCo
    /// checks every allocation against the data's own size and raises "Stack overflow",
    /// returned as [`MjError::Engine`]. Sizes above `i32::MAX` are clamped to it.
    pub fn set_stack_size(&mut self, n: usize) {
        self.m_mut().nstack = c_int::try_from(n).unwrap_or(c_int::MAX);
    }

    fn count(&self, kind: ObjKind) -> usize {
        match kind {
            ObjKind::Body => self.nbody(),
            ObjKind::Joint => self.njnt(),
            ObjKind::Site => self.nsite(),
            ObjKind::Actuator => self.nu(),
            ObjKind::Sensor => self.nsensor(),
            ObjKind::Geom => self.ngeom(),
            ObjKind::Equality => self.neq(),
            ObjKind::Tendon => self.ntendon(),
        }
    }

    /// The name of object `id`, if it has one.
    pub fn name(&self, kind: ObjKind, id: usize) -> Option<String> {
        if id >= self.count(kind) {
            return None;
        }
        // SAFETY: the model is valid and `id` was checked against the object count.
        let p = unsafe { sys::mj_id2name(self.raw(), kind.raw(), id as c_int) };
        if p.is_null() {
            return None;
        }
        // SAFETY: a non-null result points into the model's NUL-terminated name buffer.
        Some(unsafe { CStr::from_ptr(p) }.to_string_lossy().into_owned())
    }

    /// All names of one kind (unnamed objects are skipped).
    pub fn names(&self, kind: ObjKind) -> Vec<String> {
        (0..self.count(kind))
            .filter_map(|i| self.name(kind, i))
            .collect()
    }

    /// Looks an object up by name.
    ///
    /// # Errors
    /// [`MjError::NameNotFound`], listing the names of that kind that exist.
    pub fn id(&self, kind: ObjKind, name: &str) -> Result<usize, MjError> {
        let not_found = || MjError::NameNotFound {
            kind: kind.label(),
            name: name.to_string(),
            available: self.names(kind),
        };
        let c = CString::new(name).map_err(|_| not_found())?;
        // SAFETY: the model is valid and `c` is NUL-terminated.
        let id = unsafe { sys::mj_name2id(self.raw(), kind.raw(), c.as_ptr()) };
        usize::try_from(id).map_err(|_| not_found())
    }

    /// Returns an error unless `id < count(kind)`.
    pub fn check_id(&self, kind: ObjKind, id: usize) -> Result<(), MjError> {
        let count = self.count(kind);
        if id < count {
            Ok(())
        } else {
            Err(MjError::IdOutOfRange {
                kind: kind.label(),
                id,
                count,
            })
        }
    }

    /// Type of joint `j`.
    ///
    /// # Panics
    /// If `j >= njnt` (a programmer error: ids come from the model).
    pub fn joint_kind(&self, j: usize) -> JointKind {
        match self.jnt_type()[j] as u32 {
            sys::mjJNT_FREE => JointKind::Free,
            sys::mjJNT_BALL => JointKind::Ball,
            sys::mjJNT_SLIDE => JointKind::Slide,
            _ => JointKind::Hinge,
        }
    }
}

/// Read-only (and, for tunable physical parameters, writable) views of the model's arrays. Each
/// length is written once, next to the field, from the model's own counts.
macro_rules! model_arrays {
    ($( $(#[$doc:meta])* $field:ident : $elem:ty, $count:ident; )*) => {
        impl Model {
            $(
                $(#[$doc])*
                pub fn $field(&self) -> &[$elem] {
                    let n = self.$count();
                    // SAFETY: MuJoCo allocates `$field` with `$count` rows of exactly the
                    // element layout `$elem` (a scalar or a fixed-size row of mjtNum/int), and
                    // the buffer lives as long as the model borrowed here.
                    unsafe { std::slice::from_raw_parts(self.m().$field as *const $elem, n) }
                }
            )*
        }
    };
}

macro_rules! model_arrays_mut {
    ($( $(#[$doc:meta])* $name:ident => $field:ident : $elem:ty, $count:ident; )*) => {
        impl Model {
            $(
                $(#[$doc])*
                pub fn $name(&mut self) -> &mut [$elem] {
                    let n = self.$count();
                    // SAFETY: as for the read-only view; `&mut self` makes the access exclusive,
                    // and no data is stepping on this model while it is borrowed mutably.
                    unsafe { std::slice::from_raw_parts_mut(self.m_mut().$field as *mut $elem, n) }
                }
            )*
        }
    };
}

model_arrays! {
    /// Parent body id of each body.
    body_parentid: i32, nbody;
    /// Number of joints of each body.
    body_jntnum: i32, nbody;
    /// First joint id of each body (-1: none).
    body_jntadr: i32, nbody;
    /// Id of the body each body is welded to (itself if it has a joint; 0: the world).
    body_weldid: i32, nbody;
    /// Body frame position in the parent frame (m).
    body_pos: [f64; 3], nbody;
    /// Body frame orientation in the parent frame (w, x, y, z).
    body_quat: [f64; 4], nbody;
    /// COM position in the body frame (m).
    body_ipos: [f64; 3], nbody;
    /// Principal inertia frame orientation in the body frame.
    body_iquat: [f64; 4], nbody;
    /// Body mass (kg).
    body_mass: f64, nbody;
    /// Principal inertia about the COM (kg m²).
    body_inertia: [f64; 3], nbody;
    /// Joint type (`mjtJoint` as int).
    jnt_type: i32, njnt;
    /// Body id of each joint.
    jnt_bodyid: i32, njnt;
    /// First qpos address of each joint.
    jnt_qposadr: i32, njnt;
    /// First dof address of each joint.
    jnt_dofadr: i32, njnt;
    /// Whether each joint is limited.
    jnt_limited: u8, njnt;
    /// Joint anchor in the body frame (m).
    jnt_pos: [f64; 3], njnt;
    /// Joint axis in the body frame.
    jnt_axis: [f64; 3], njnt;
    /// Joint stiffness (N m/rad).
    jnt_stiffness: f64, njnt;
    /// Dry friction of each dof (N m).
    dof_frictionloss: f64, nv;
    /// Armature (rotor inertia) of each dof (kg m²).
    dof_armature: f64, nv;
    /// Viscous damping of each dof (N m s/rad).
    dof_damping: f64, nv;
    /// Body id of each site.
    site_bodyid: i32, nsite;
    /// Site position in its body frame (m).
    site_pos: [f64; 3], nsite;
    /// Site orientation in its body frame (w, x, y, z).
    site_quat: [f64; 4], nsite;
    /// Transmission type of each actuator (`mjtTrn`).
    actuator_trntype: i32, nu;
    /// Transmission target ids of each actuator.
    actuator_trnid: [i32; 2], nu;
    /// Gear of each actuator.
    actuator_gear: [f64; 6], nu;
    /// Whether each actuator's control is clamped.
    actuator_ctrllimited: u8, nu;
    /// Control range of each actuator (used when `ctrllimited`).
    actuator_ctrlrange: [f64; 2], nu;
    /// Whether each actuator's force is clamped.
    actuator_forcelimited: u8, nu;
    /// Force range of each actuator (used when `forcelimited`), in actuator units.
    actuator_forcerange: [f64; 2], nu;
    /// Activation dynamics type of each actuator (`mjtDyn`).
    actuator_dyntype: i32, nu;
    /// Gain type of each actuator (`mjtGain`).
    actuator_gaintype: i32, nu;
    /// Bias type of each actuator (`mjtBias`).
    actuator_biastype: i32, nu;
    /// Gain parameters of each actuator (`mjNGAIN` = 10 in 2.2.2).
    actuator_gainprm: [f64; 10], nu;
    /// Bias parameters of each actuator (`mjNBIAS` = 10 in 2.2.2).
    actuator_biasprm: [f64; 10], nu;
    /// Joint limits (rad for hinges; used when `jnt_limited`).
    jnt_range: [f64; 2], njnt;
    /// Equality constraint type (`mjtEq`).
    eq_type: i32, neq;
    /// First object of each equality constraint.
    eq_obj1id: i32, neq;
    /// Second object of each equality constraint (-1: the world).
    eq_obj2id: i32, neq;
    /// Whether each equality constraint is active initially.
    eq_active: u8, neq;
    /// Number of objects in each tendon's path.
    tendon_num: i32, ntendon;
    /// Body pair each exclusion names: (body1 + 1) << 16 + body2 + 1.
    exclude_signature: i32, nexclude;
    /// Body id of each geom.
    geom_bodyid: i32, ngeom;
    /// Contact type bits of each geom.
    geom_contype: i32, ngeom;
    /// Contact affinity bits of each geom.
    geom_conaffinity: i32, ngeom;
    /// Sensor type (`mjtSensor`).
    sensor_type: i32, nsensor;
    /// Sensorized object id.
    sensor_objid: i32, nsensor;
    /// Sensor output dimension.
    sensor_dim: i32, nsensor;
    /// Sensor address in `sensordata`.
    sensor_adr: i32, nsensor;
    /// Reference configuration: a hinge turns its body by `qpos - qpos0`.
    qpos0: f64, nq;
}

model_arrays_mut! {
    /// Body masses, for in-memory perturbation (kg).
    body_mass_mut => body_mass: f64, nbody;
    /// Principal inertias, for in-memory perturbation (kg m²).
    body_inertia_mut => body_inertia: [f64; 3], nbody;
    /// COM positions, for in-memory perturbation (m, body frame).
    body_ipos_mut => body_ipos: [f64; 3], nbody;
    /// Principal-axes orientations, for in-memory perturbation (w, x, y, z; body frame).
    body_iquat_mut => body_iquat: [f64; 4], nbody;
    /// Dof damping, for in-memory perturbation (N m s/rad).
    dof_damping_mut => dof_damping: f64, nv;
    /// Dof dry friction, for in-memory perturbation (N m).
    dof_frictionloss_mut => dof_frictionloss: f64, nv;
    /// Dof armature, for in-memory perturbation (kg m²).
    dof_armature_mut => dof_armature: f64, nv;
}

impl Model {
    /// Whether `actuator` is a joint-transmission motor, and if so on which joint.
    pub fn actuator_joint(&self, actuator: usize) -> Option<usize> {
        let trn = *self.actuator_trntype().get(actuator)?;
        if trn as u32 != sys::mjTRN_JOINT {
            return None;
        }
        usize::try_from(self.actuator_trnid()[actuator][0]).ok()
    }

    /// `mjtDyn` code of an actuator without activation dynamics.
    pub const DYN_NONE: i32 = sys::mjDYN_NONE as i32;
    /// `mjtGain` code of a fixed gain.
    pub const GAIN_FIXED: i32 = sys::mjGAIN_FIXED as i32;
    /// `mjtBias` code of an actuator without bias.
    pub const BIAS_NONE: i32 = sys::mjBIAS_NONE as i32;
    /// `mjtEq` codes, in order: connect, weld, joint, tendon, distance.
    pub const EQ_LABELS: [&'static str; 5] = ["connect", "weld", "joint", "tendon", "distance"];

    /// `mjtSensor` code of a force sensor (for matching `sensor_type`).
    pub const SENSOR_FORCE: i32 = sys::mjSENS_FORCE as i32;
    /// `mjtSensor` code of a torque sensor (for matching `sensor_type`).
    pub const SENSOR_TORQUE: i32 = sys::mjSENS_TORQUE as i32;
}

/// The `mjtDisableBit` of a `<flag>` name.
fn disable_bit(flag: &str) -> Option<c_int> {
    let bit = match flag {
        "constraint" => sys::mjDSBL_CONSTRAINT,
        "frictionloss" => sys::mjDSBL_FRICTIONLOSS,
        "warmstart" => sys::mjDSBL_WARMSTART,
        "refsafe" => sys::mjDSBL_REFSAFE,
        "sensor" => sys::mjDSBL_SENSOR,
        "equality" => sys::mjDSBL_EQUALITY,
        "limit" => sys::mjDSBL_LIMIT,
        "contact" => sys::mjDSBL_CONTACT,
        "passive" => sys::mjDSBL_PASSIVE,
        "gravity" => sys::mjDSBL_GRAVITY,
        "clampctrl" => sys::mjDSBL_CLAMPCTRL,
        "filterparent" => sys::mjDSBL_FILTERPARENT,
        "actuation" => sys::mjDSBL_ACTUATION,
        _ => return None,
    };
    Some(bit as c_int)
}
