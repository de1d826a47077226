//! The FMI 2.0 contract of docs/spec/fmi-contract.md, checked on every packed FMU through
//! rust-fmi: misuse is refused with the right status and a log line naming the function and
//! the variable, and the instance stays usable; FMU states round-trip bit for bit; instances
//! are independent, also on several threads.

mod common;

use common::*;
use fmi::fmi2::instance::{CoSimulation, Common};
use fmi::fmi2::CallbackFunctions;
use fmi::traits::{FmiImport, FmiInstance};

const H: f64 = 1e-3;

/// Every test runs on every FMU of the project.
fn each_fmu(test: impl Fn(&Fmu)) {
    for id in model_ids() {
        test(&load(id));
    }
}

#[test]
fn do_step_before_initialisation_is_refused_and_harmless() {
    each_fmu(|fmu| {
        let name = format!("{}-early-step", fmu.id);
        let mut inst = fmu.import.instantiate_cs(&name, false, false).unwrap();
        assert_eq!(status(inst.do_step(0.0, H, true)), "Error");
        assert_logged(
            &name,
            &["fmi2DoStep", "illegal call sequence", "Instantiated"],
        );
        inst.setup_experiment(None, 0.0, None).unwrap();
        Common::enter_initialization_mode(&mut inst).unwrap();
        Common::exit_initialization_mode(&mut inst).unwrap();
        step(&mut inst, 0.0, H);
    });
}

#[test]
fn setting_an_output_is_refused_and_changes_nothing() {
    each_fmu(|fmu| {
        let name = format!("{}-set-output", fmu.id);
        let mut inst = fmu.started(&name, |_| {});
        run(fmu, &mut inst, 0.0, H, 5);
        let out = fmu.reals("output");
        let vr = fmu.vr(&out[0]);
        let before = get1(&mut inst, vr);
        assert_eq!(status(inst.set_real(&[vr], &[before + 1.0])), "Error");
        assert_logged(&name, &["fmi2SetReal", &out[0], "output"]);
        assert_eq!(get1(&mut inst, vr).to_bits(), before.to_bits());
        step(&mut inst, 5.0 * H, H);
    });
}

#[test]
fn a_parameter_is_fixed_after_initialisation() {
    each_fmu(|fmu| {
        let name = format!("{}-set-parameter", fmu.id);
        let params = fmu.reals("parameter");
        let Some(p) = params.first() else { return };
        let mut inst = fmu.started(&name, |_| {});
        assert_eq!(
            status(inst.set_real(&[fmu.vr(p)], &[fmu.start(p)])),
            "Error"
        );
        assert_logged(&name, &["fmi2SetReal", p, "fixed parameter"]);
        step(&mut inst, 0.0, H);
    });
}

#[test]
fn unknown_value_references_are_refused() {
    each_fmu(|fmu| {
        let name = format!("{}-unknown-vr", fmu.id);
        let mut inst = fmu.started(&name, |_| {});
        let mut v = [0.0; 2];
        let known = fmu.vr(&fmu.reals("output")[0]);
        assert_eq!(status(inst.get_real(&[known, 9999], &mut v)), "Error");
        assert_logged(&name, &["fmi2GetReal", "unknown value reference 9999"]);
        assert_eq!(
            v,
            [0.0, 0.0],
            "nothing is written when one reference is unknown"
        );
        assert_eq!(status(inst.set_boolean(&[4242], &[1])), "Error");
        assert_logged(&name, &["fmi2SetBoolean", "unknown value reference 4242"]);
        step(&mut inst, 0.0, H);
    });
}

#[test]
fn non_finite_inputs_are_refused_with_the_variable_named() {
    each_fmu(|fmu| {
        let name = format!("{}-nan-input", fmu.id);
        let mut inst = fmu.started(&name, |_| {});
        let inputs = fmu.reals("input");
        let Some(input) = inputs.first() else { return };
        let vrs = fmu.vrs(&inputs.iter().map(String::as_str).collect::<Vec<_>>());
        let before = get(&mut inst, &vrs);
        for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
            assert_eq!(status(inst.set_real(&[vrs[0]], &[bad])), "Error");
        }
        assert_logged(&name, &["fmi2SetReal", input, "not finite"]);
        assert_eq!(
            get(&mut inst, &vrs),
            before,
            "a refused set changes no input"
        );
        let rows = run(fmu, &mut inst, 0.0, H, 10);
        assert!(rows.iter().flatten().all(|v| v.is_finite()));
    });
}

#[test]
fn bad_step_sizes_and_communication_points_are_refused() {
    each_fmu(|fmu| {
        let name = format!("{}-bad-steps", fmu.id);
        let mut inst = fmu.started(&name, |_| {});
        run(fmu, &mut inst, 0.0, H, 3);
        let t = 3.0 * H;
        for h in [0.0, -H, f64::NAN] {
            assert_eq!(status(inst.do_step(t, h, true)), "Error", "h = {h}");
        }
        assert_logged(&name, &["fmi2DoStep", "communicationStepSize = 0"]);
        assert_logged(&name, &["fmi2DoStep", "communicationStepSize = -0.001"]);
        assert_eq!(status(inst.do_step(t + 0.5, H, true)), "Error");
        assert_logged(
            &name,
            &["fmi2DoStep", "currentCommunicationPoint = 0.503", "differs"],
        );
        // The master's t0 + n·h differs from the FMU's sum of steps by rounding: accepted.
        step(&mut inst, t * (1.0 + 1e-14), H);
        let mut last = 0.0;
        assert!(inst.last_successful_time().is_ok());
        last += inst.last_successful_time().unwrap();
        assert!(
            (last - 4.0 * H).abs() < 1e-15,
            "time after the step is the point + h: {last}"
        );
    });
}

#[test]
fn wrong_guid_and_wrong_type_give_null_with_a_log_line() {
    each_fmu(|fmu| {
        let binding = fmu.import.binding(fmu.id).unwrap();
        let callbacks = CallbackFunctions::default();
        let name = format!("{}-bad-guid", fmu.id);
        let cname = std::ffi::CString::new(name.clone()).unwrap();
        let good = std::ffi::CString::new(fmu.import.model_description().guid.clone()).unwrap();
        let bad = c"{00000000-0000-0000-0000-000000000000}";
        let cb = &callbacks as *const CallbackFunctions as *const _;
        unsafe {
            let c = binding.fmi2Instantiate(
                cname.as_ptr(),
                1,
                bad.as_ptr(),
                std::ptr::null(),
                cb,
                0,
                0,
            );
            assert!(c.is_null(), "wrong GUID must give NULL");
            assert_logged(&name, &["fmi2Instantiate", "GUID", "does not match"]);
            let c = binding.fmi2Instantiate(
                cname.as_ptr(),
                0,
                good.as_ptr(),
                std::ptr::null(),
                cb,
                0,
                0,
            );
            assert!(c.is_null(), "Model Exchange must give NULL");
            assert_logged(&name, &["fmi2Instantiate", "fmuType"]);
            let c = binding.fmi2Instantiate(
                cname.as_ptr(),
                1,
                good.as_ptr(),
                std::ptr::null(),
                std::ptr::null(),
                0,
                0,
            );
            assert!(c.is_null(), "NULL callbacks must give NULL");
            // A NULL logger is allowed: nothing is logged, everything works.
            let quiet = CallbackFunctions {
                logger: None,
                ..CallbackFunctions::default()
            };
            let c = binding.fmi2Instantiate(
                cname.as_ptr(),
                1,
                good.as_ptr(),
                std::ptr::null(),
                &quiet as *const _ as *const _,
                0,
                1,
            );
            assert!(!c.is_null());
            assert_eq!(
                binding.fmi2DoStep(c, 0.0, H, 1),
                3,
                "refused without a logger to tell"
            );
            assert_eq!(binding.fmi2SetupExperiment(c, 0, 0.0, 0.0, 0, 0.0), 0);
            assert_eq!(binding.fmi2EnterInitializationMode(c), 0);
            assert_eq!(binding.fmi2ExitInitializationMode(c), 0);
            assert_eq!(binding.fmi2DoStep(c, 0.0, H, 1), 0);
            // NULL arrays with n > 0 are refused, n = 0 is a no-op.
            let mut v = 0.0;
            assert_eq!(binding.fmi2GetReal(c, std::ptr::null(), 1, &mut v), 3);
            assert_eq!(
                binding.fmi2GetReal(c, std::ptr::null(), 0, std::ptr::null_mut()),
                0
            );
            binding.fmi2FreeInstance(c);
        }
    });
}

#[test]
fn fmu_state_round_trip_is_bit_identical() {
    each_fmu(|fmu| {
        let name = format!("{}-state", fmu.id);
        let mut inst = fmu.started(&name, |_| {});
        run(fmu, &mut inst, 0.0, H, 200);
        let t1 = 200.0 * H;
        let saved = inst.get_fmu_state().unwrap();
        let blob = inst.serialize_fmu_state(&saved).unwrap();
        let reference = run(fmu, &mut inst, t1, H, 300);

        // Back in the same instance, from the in-memory state and from the blob.
        assert_eq!(status(Result::from(inst.set_fmu_state(&saved))), "OK");
        assert_bitwise_equal(
            &reference,
            &run(fmu, &mut inst, t1, H, 300),
            "in-memory state",
        );
        let restored = inst.deserialize_fmu_state(&blob).unwrap();
        assert_eq!(status(Result::from(inst.set_fmu_state(&restored))), "OK");
        assert_bitwise_equal(
            &reference,
            &run(fmu, &mut inst, t1, H, 300),
            "deserialised state",
        );

        // In a fresh instance of the same FMU.
        let other = format!("{}-state-other", fmu.id);
        let mut fresh = fmu.started(&other, |_| {});
        let s = fresh.deserialize_fmu_state(&blob).unwrap();
        assert_eq!(status(Result::from(fresh.set_fmu_state(&s))), "OK");
        assert_bitwise_equal(
            &reference,
            &run(fmu, &mut fresh, t1, H, 300),
            "state moved to another instance",
        );
    });
}

#[test]
fn damaged_state_blobs_are_refused_and_the_instance_goes_on() {
    each_fmu(|fmu| {
        let name = format!("{}-bad-blob", fmu.id);
        let mut inst = fmu.started(&name, |_| {});
        run(fmu, &mut inst, 0.0, H, 10);
        let s = inst.get_fmu_state().unwrap();
        let blob = inst.serialize_fmu_state(&s).unwrap();
        let cases: Vec<(&str, Vec<u8>)> = vec![
            ("truncated", blob[..blob.len() / 2].to_vec()),
            ("checksum", {
                let mut b = blob.clone();
                let mid = b.len() - 12;
                b[mid] ^= 0x40;
                b
            }),
            ("bad magic", {
                let mut b = blob.clone();
                b[0] = b'X';
                b
            }),
            ("format", {
                let mut b = blob.clone();
                b[8] = 99;
                b
            }),
            ("of model", {
                // Another model identifier of the same length.
                let mut b = blob.clone();
                b[14] ^= 0x20;
                b
            }),
            ("GUID", {
                let mut b = blob.clone();
                let at = 14 + fmu.id.len() + 2 + 5;
                b[at] = if b[at] == b'0' { b'1' } else { b'0' };
                b
            }),
            ("truncated", Vec::new()),
        ];
        for (why, bad) in &cases {
            assert_eq!(status(inst.deserialize_fmu_state(bad)), "Error", "{why}");
            assert_logged(&name, &["fmi2DeSerializeFMUstate", why]);
        }
        let rows = run(fmu, &mut inst, 10.0 * H, H, 10);
        assert!(rows.iter().flatten().all(|v| v.is_finite()));
    });
}

#[test]
fn two_instances_are_independent() {
    each_fmu(|fmu| {
        let mut solo = fmu.started(&format!("{}-solo", fmu.id), |_| {});
        let reference = run(fmu, &mut solo, 0.0, H, 200);
        let mut a = fmu.started(&format!("{}-a", fmu.id), |_| {});
        let mut b = fmu.started(&format!("{}-b", fmu.id), |_| {});
        let mut rows = Vec::new();
        for k in 0..200 {
            let t = k as f64 * H;
            rows.push(run(fmu, &mut a, t, H, 1).pop().unwrap());
            // b runs twice as fast in time and is reset halfway: none of it may reach a.
            run(fmu, &mut b, 2.0 * t, H, 2);
            if k == 100 {
                Common::reset(&mut b).unwrap();
                b.setup_experiment(None, 2.0 * (t + H), None).unwrap();
                Common::enter_initialization_mode(&mut b).unwrap();
                Common::exit_initialization_mode(&mut b).unwrap();
            }
        }
        assert_bitwise_equal(&reference, &rows, "instance a beside instance b");
    });
}

#[test]
fn instances_on_four_threads_agree_with_one() {
    each_fmu(|fmu| {
        let mut solo = fmu.started(&format!("{}-thread-ref", fmu.id), |_| {});
        let reference = run(fmu, &mut solo, 0.0, H, 2000);
        std::thread::scope(|s| {
            let handles: Vec<_> = (0..4)
                .map(|k| {
                    let reference = &reference;
                    s.spawn(move || {
                        let mut inst = fmu.started(&format!("{}-thread-{k}", fmu.id), |_| {});
                        assert_bitwise_equal(
                            reference,
                            &run(fmu, &mut inst, 0.0, H, 2000),
                            "threaded instance",
                        );
                    })
                })
                .collect();
            for h in handles {
                h.join().unwrap();
            }
        });
    });
}

#[test]
fn reset_returns_to_the_instantiated_state() {
    each_fmu(|fmu| {
        let mut first = fmu.started(&format!("{}-reset-ref", fmu.id), |_| {});
        let reference = run(fmu, &mut first, 0.0, H, 100);
        let mut inst = fmu.started(&format!("{}-reset", fmu.id), |_| {});
        run(fmu, &mut inst, 0.0, H, 57);
        Common::reset(&mut inst).unwrap();
        assert_eq!(
            status(inst.do_step(0.0, H, true)),
            "Error",
            "reset leaves initialisation"
        );
        inst.setup_experiment(None, 0.0, None).unwrap();
        Common::enter_initialization_mode(&mut inst).unwrap();
        Common::exit_initialization_mode(&mut inst).unwrap();
        assert_bitwise_equal(
            &reference,
            &run(fmu, &mut inst, 0.0, H, 100),
            "after fmi2Reset",
        );
    });
}

#[test]
fn debug_logging_refuses_unknown_categories() {
    each_fmu(|fmu| {
        let name = format!("{}-categories", fmu.id);
        let mut inst = fmu.started(&name, |_| {});
        assert!(
            Common::set_debug_logging(&mut inst, true, &["logEvents", "logStatusError"]).is_ok()
        );
        assert_eq!(
            status(Common::set_debug_logging(
                &mut inst,
                true,
                &["logNoSuchThing"]
            )),
            "Error"
        );
        assert_logged(&name, &["fmi2SetDebugLogging", "logNoSuchThing"]);
        assert_eq!(inst.name(), name);
    });
}
