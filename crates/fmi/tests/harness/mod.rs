//! A small harness over an exported FMU's shared object, shared by the boundary tests, the leak
//! check, the `lifecycle` example and the `cs_cost` benchmark.
//!
//! [`export`] builds the runtime (`cargo build --release --workspace --tests`, once per process) and
//! the `kirchhoff` binary if it is missing, runs `kirchhoff export-fmu`, and unpacks the archive
//! into a temporary folder; [`Fmu::open`] dlopens `binaries/linux64/NAME.so` and reads the value
//! references from `modelDescription.xml`. Every `fmi2…` function is called through its C
//! signature (fmi-sys's bindgen types from the standard's headers); [`Instance`] frees its
//! instance when dropped. The raw table ([`Fmu::lib`]) is there for the calls a test makes on
//! purpose with bad arguments.
#![allow(dead_code)]

use std::ffi::{CStr, CString};
use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::OnceLock;

pub use fmi_sys::fmi2::*;

pub const OK: fmi2Status = fmi2Status_fmi2OK;
pub const ERROR: fmi2Status = fmi2Status_fmi2Error;
pub const CS: fmi2Type = fmi2Type_fmi2CoSimulation;
pub const ME: fmi2Type = fmi2Type_fmi2ModelExchange;

/// The workspace's root.
pub fn workspace() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..").canonicalize().expect("the workspace")
}

/// The `release` folder of the target directory this executable was built in
/// (`target/release/deps/…`, `target/release/examples/…`, or `target/debug/…` for a debug build).
pub fn release_dir() -> PathBuf {
    let exe = std::env::current_exe().expect("the test executable");
    let profile = exe
        .ancestors()
        .find(|d| d.file_name().is_some_and(|n| n == "release" || n == "debug"))
        .expect("a cargo target directory");
    profile.parent().expect("the target directory").join("release")
}

fn cargo(args: &[&str]) {
    let cargo = std::env::var_os("CARGO").unwrap_or_else(|| "cargo".into());
    let status = Command::new(cargo).args(args).current_dir(workspace()).status().expect("cargo runs");
    assert!(status.success(), "cargo {} failed", args.join(" "));
}

/// Builds the FMU runtime and the `kirchhoff` binary, once per process, and returns the binary.
/// `cargo build --workspace --tests` is what `cargo test --workspace` has just built (the
/// runtime, a `cdylib` and `rlib`, lands in `deps/` as a dependency of this crate's tests, with
/// the test build's features): a no-op there, and a build with the same features when a single
/// test runs. (`cargo build -p kirchhoff-fmi` would resolve other features and rebuild half the
/// dependency tree.)
pub fn build() -> &'static Path {
    static BUILT: OnceLock<PathBuf> = OnceLock::new();
    BUILT.get_or_init(|| {
        cargo(&["build", "--release", "--workspace", "--tests"]);
        release_dir().join("kirchhoff")
    })
}

/// The runtime shared object the test build made.
pub fn runtime() -> PathBuf {
    release_dir().join("deps").join("libkirchhoff_fmi.so")
}

/// An unpacked FMU in a temporary folder (removed when dropped).
pub struct Unpacked {
    pub dir: tempfile::TempDir,
    pub name: String,
}

/// Exports `model` (a path relative to the workspace) as `--kind kind` and unpacks it.
pub fn export(model: &str, kind: &str) -> Unpacked {
    let bin = build();
    let name = Path::new(model).file_stem().unwrap().to_string_lossy().into_owned();
    let dir = tempfile::Builder::new().prefix("kirchhoff-fmi-").tempdir().expect("a temporary folder");
    let fmu = dir.path().join(format!("{name}.fmu"));
    let runtime = runtime();
    let out = Command::new(bin)
        .arg("export-fmu")
        .arg(workspace().join(model))
        .arg("-o")
        .arg(&fmu)
        .args(["--kind", kind, "--runtime"])
        .arg(&runtime)
        .output()
        .expect("kirchhoff runs");
    assert!(out.status.success(), "export-fmu {model}: {}", String::from_utf8_lossy(&out.stderr));
    let file = std::fs::File::open(&fmu).expect("the FMU");
    zip::ZipArchive::new(file).expect("a zip archive").extract(dir.path().join("unpacked")).expect("unzip");
    Unpacked { dir, name }
}

impl Unpacked {
    /// The unpacked archive's root.
    pub fn root(&self) -> PathBuf {
        self.dir.path().join("unpacked")
    }

    /// Opens its shared object; the folder lives as long as the [`Fmu`].
    pub fn open(self) -> Fmu {
        let mut fmu = Fmu::open(&self.root(), &self.name);
        fmu._tmp = Some(self.dir);
        fmu
    }
}

/// One variable of the model description.
#[derive(Clone, Debug)]
pub struct Var {
    pub name: String,
    pub vr: u32,
    pub causality: String,
}

/// The value of attribute `key` in the tag `tag` (a `<…>` without its brackets).
fn attribute<'a>(tag: &'a str, key: &str) -> Option<&'a str> {
    let pat = format!(" {key}=\"");
    let start = tag.find(&pat)? + pat.len();
    let len = tag[start..].find('"')?;
    Some(&tag[start..start + len])
}

/// The GUID and the variables of a `modelDescription.xml` (the few attributes the tests use,
/// read from the tags as Kirchhoff writes them: one `<ScalarVariable …>` tag per variable).
pub fn read_description(xml: &str) -> (String, Vec<Var>) {
    let root = xml.split("<fmiModelDescription").nth(1).expect("an fmiModelDescription element");
    let guid = attribute(&root[..root.find('>').unwrap()], "guid").expect("a guid").to_string();
    let vars = xml
        .split("<ScalarVariable")
        .skip(1)
        .map(|s| {
            let tag = &s[..s.find('>').expect("a closed tag")];
            Var {
                name: attribute(tag, "name").expect("a name").replace("&quot;", "\"").replace("&amp;", "&"),
                vr: attribute(tag, "valueReference").expect("a value reference").parse().unwrap(),
                causality: attribute(tag, "causality").unwrap_or("local").to_string(),
            }
        })
        .collect();
    (guid, vars)
}

/// An FMU's shared object, loaded, with its description.
pub struct Fmu {
    lib: Fmi2Binding,
    /// The unpacked archive's root.
    pub root: PathBuf,
    /// The temporary folder it is in, if it is one (removed after the library is closed).
    _tmp: Option<tempfile::TempDir>,
    pub guid: String,
    pub vars: Vec<Var>,
    resources: CString,
}

impl Fmu {
    /// Loads `root/binaries/linux64/NAME.so` and reads `root/modelDescription.xml`.
    pub fn open(root: &Path, name: &str) -> Fmu {
        let xml = std::fs::read_to_string(root.join("modelDescription.xml")).expect("modelDescription.xml");
        let (guid, vars) = read_description(&xml);
        let so = root.join("binaries/linux64").join(format!("{name}.so"));
        // SAFETY: the library is the FMU's runtime, whose initialisers are Rust's and the C
        // libraries' (no constructors with preconditions); every symbol is then looked up by its
        // FMI 2.0 name and typed with the standard header's signature (fmi-sys's bindings).
        let lib = unsafe {
            let library =
                libloading::Library::new(&so).unwrap_or_else(|e| panic!("dlopen {}: {e}", so.display()));
            Fmi2Binding::from_library(library).expect("the fmi2 symbols")
        };
        let uri = format!("file://{}", root.join("resources").display());
        Fmu { lib, root: root.to_path_buf(), _tmp: None, guid, vars, resources: CString::new(uri).unwrap() }
    }

    /// Drops everything but the library, which stays loaded to the end of the process (a leak
    /// report made at exit can then name the frames inside it). The function table holds no
    /// heap memory: nothing is lost but the mapping.
    pub fn keep_loaded(self) {
        let Fmu { lib, .. } = self;
        std::mem::forget(lib);
    }

    /// The raw function table, for calls made on purpose with bad arguments.
    pub fn lib(&self) -> &Fmi2Binding {
        &self.lib
    }

    /// The value reference of variable `name`.
    pub fn vr(&self, name: &str) -> u32 {
        self.vars.iter().find(|v| v.name == name).unwrap_or_else(|| panic!("no variable `{name}`")).vr
    }

    /// The outputs' names and value references, in value-reference order.
    pub fn outputs(&self) -> Vec<(String, u32)> {
        self.vars.iter().filter(|v| v.causality == "output").map(|v| (v.name.clone(), v.vr)).collect()
    }

    /// `fmi2Instantiate` with this FMU's GUID and resources, no logger: `None` for a null
    /// component.
    pub fn instantiate(&self, name: &str, kind: fmi2Type) -> Option<Instance<'_>> {
        self.instantiate_with(name, kind, &self.guid.clone(), None)
    }

    /// `fmi2Instantiate` with `guid` and `logger` (`None`: a null logger).
    pub fn instantiate_with(
        &self,
        name: &str,
        kind: fmi2Type,
        guid: &str,
        logger: fmi2CallbackLogger,
    ) -> Option<Instance<'_>> {
        // FMI 2.0 lets the FMU keep the pointer until fmi2FreeInstance: it lives in the instance.
        let callbacks = Box::new(fmi2CallbackFunctions {
            logger,
            allocateMemory: None,
            freeMemory: None,
            stepFinished: None,
            componentEnvironment: std::ptr::null_mut(),
        });
        let (name, guid) = (CString::new(name).unwrap(), CString::new(guid).unwrap());
        // SAFETY: every pointer is a NUL-terminated string or the callback struct, all alive for
        // the call (and the struct for the instance's life); the signature is the header's.
        let c = unsafe {
            self.lib.fmi2Instantiate(
                name.as_ptr(),
                kind,
                guid.as_ptr(),
                self.resources.as_ptr(),
                &*callbacks,
                0,
                0,
            )
        };
        (!c.is_null()).then_some(Instance { fmu: self, c, _callbacks: callbacks })
    }
}

/// A live instance; dropping it calls `fmi2FreeInstance`.
pub struct Instance<'a> {
    fmu: &'a Fmu,
    c: fmi2Component,
    _callbacks: Box<fmi2CallbackFunctions>,
}

// SAFETY (for every call below): `self.c` is the component fmi2Instantiate returned and that
// only `drop` frees; the arrays passed are live slices of the length given; the signatures are
// the FMI 2.0 header's, as bindgen read them.
impl Instance<'_> {
    /// The component pointer (for calls after it is freed, on purpose).
    pub fn raw(&self) -> fmi2Component {
        self.c
    }

    pub fn setup(&self, tolerance: Option<f64>, start: f64, stop: Option<f64>) -> fmi2Status {
        let (td, sd) = (tolerance.is_some() as fmi2Boolean, stop.is_some() as fmi2Boolean);
        // SAFETY: see the impl block.
        unsafe {
            self.fmu.lib.fmi2SetupExperiment(
                self.c,
                td,
                tolerance.unwrap_or(0.0),
                start,
                sd,
                stop.unwrap_or(0.0),
            )
        }
    }

    pub fn enter_init(&self) -> fmi2Status {
        // SAFETY: see the impl block.
        unsafe { self.fmu.lib.fmi2EnterInitializationMode(self.c) }
    }

    pub fn exit_init(&self) -> fmi2Status {
        // SAFETY: see the impl block.
        unsafe { self.fmu.lib.fmi2ExitInitializationMode(self.c) }
    }

    /// `fmi2SetupExperiment` (no tolerance, start 0, the stop given), enter and exit
    /// initialisation; panics unless all return fmi2OK.
    pub fn initialise(&self, stop: f64) {
        assert_eq!(self.setup(None, 0.0, Some(stop)), OK, "fmi2SetupExperiment");
        assert_eq!(self.enter_init(), OK, "fmi2EnterInitializationMode");
        assert_eq!(self.exit_init(), OK, "fmi2ExitInitializationMode");
    }

    pub fn do_step(&self, t: f64, h: f64) -> fmi2Status {
        // SAFETY: see the impl block.
        unsafe { self.fmu.lib.fmi2DoStep(self.c, t, h, 1) }
    }

    pub fn get_real(&self, vrs: &[u32], out: &mut [f64]) -> fmi2Status {
        assert_eq!(vrs.len(), out.len());
        // SAFETY: see the impl block.
        unsafe { self.fmu.lib.fmi2GetReal(self.c, vrs.as_ptr(), vrs.len(), out.as_mut_ptr()) }
    }

    /// One value (panics unless fmi2OK).
    pub fn real(&self, vr: u32) -> f64 {
        let mut v = [f64::NAN];
        assert_eq!(self.get_real(&[vr], &mut v), OK, "fmi2GetReal({vr})");
        v[0]
    }

    pub fn set_real(&self, vrs: &[u32], values: &[f64]) -> fmi2Status {
        assert_eq!(vrs.len(), values.len());
        // SAFETY: see the impl block.
        unsafe { self.fmu.lib.fmi2SetReal(self.c, vrs.as_ptr(), vrs.len(), values.as_ptr()) }
    }

    pub fn get_derivatives(&self, out: &mut [f64]) -> fmi2Status {
        // SAFETY: see the impl block.
        unsafe { self.fmu.lib.fmi2GetDerivatives(self.c, out.as_mut_ptr(), out.len()) }
    }

    pub fn terminate(&self) -> fmi2Status {
        // SAFETY: see the impl block.
        unsafe { self.fmu.lib.fmi2Terminate(self.c) }
    }

    pub fn reset(&self) -> fmi2Status {
        // SAFETY: see the impl block.
        unsafe { self.fmu.lib.fmi2Reset(self.c) }
    }
}

impl Drop for Instance<'_> {
    fn drop(&mut self) {
        // SAFETY: the component is live (nothing else frees it) and not used after this call.
        unsafe { self.fmu.lib.fmi2FreeInstance(self.c) }
    }
}

/// The FMI version string the runtime reports.
pub fn version(fmu: &Fmu) -> String {
    // SAFETY: fmi2GetVersion returns a static NUL-terminated string.
    unsafe { CStr::from_ptr(fmu.lib.fmi2GetVersion()) }.to_string_lossy().into_owned()
}

/// One lifecycle of the EHA plant (`eha_plant.ron`, Co-Simulation): instantiate, initialise to
/// `steps` ms, U = 10 V, `steps` steps of 1 ms reading every output, terminate, free. Returns x at
/// the end.
pub fn eha_cycle(fmu: &Fmu, steps: usize) -> f64 {
    let inst = fmu.instantiate("cycle", CS).expect("fmi2Instantiate");
    let h = 1e-3;
    inst.initialise(steps as f64 * h);
    assert_eq!(inst.set_real(&[fmu.vr("U")], &[10.0]), OK, "fmi2SetReal(U)");
    let vrs: Vec<u32> = fmu.outputs().iter().map(|o| o.1).collect();
    let mut out = vec![0.0; vrs.len()];
    for k in 0..steps {
        assert_eq!(inst.do_step(k as f64 * h, h), OK, "fmi2DoStep {k}");
        assert_eq!(inst.get_real(&vrs, &mut out), OK, "fmi2GetReal {k}");
    }
    assert_eq!(inst.terminate(), OK, "fmi2Terminate");
    inst.real(fmu.vr("x"))
}
