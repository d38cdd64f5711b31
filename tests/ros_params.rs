//! ground_control's parameters through the ROS 2 parameter services
//! (rcl_interfaces get/set_parameters, as `ros2 param` calls them): values
//! given on the command line are read back, a valid change is taken, a bad
//! value and a read-only parameter are refused with a reason.

mod common;

use std::time::Duration;

use ros2_client::rcl_interfaces::{
    GetParametersRequest, GetParametersResponse, SetParametersRequest, SetParametersResponse,
};
use ros2_client::{
    Context, ContextOptions, Message, Name, NodeName, NodeOptions, Parameter, ParameterValue,
    QosProfile, ServiceMapping, ServiceTypeName, qos::History, service::Client,
};

async fn call<Req: Message + 'static, Resp: Message + 'static>(
    node: &ros2_client::Node,
    client: &Client<Req, Resp>,
    req: Req,
) -> Resp {
    tokio::time::timeout(Duration::from_secs(20), client.wait_for_service(node))
        .await
        .expect("the service appears");
    let id = client.async_send_request(req).await.expect("sent");
    tokio::time::timeout(Duration::from_secs(20), client.async_receive_response(id))
        .await
        .expect("a response in time")
        .expect("a response")
}

/// A client of ground_control's `set_parameters`, as `ros2 param set` is.
fn set_client(
    node: &mut ros2_client::Node,
    qos: QosProfile,
) -> Client<SetParametersRequest, SetParametersResponse> {
    node.create_client::<SetParametersRequest, SetParametersResponse>(
        ServiceMapping::Enhanced,
        &Name::new("/ground_control", "set_parameters").unwrap(),
        &ServiceTypeName::new("rcl_interfaces", "SetParameters"),
        qos.clone(),
        qos,
    )
    .unwrap()
}

#[test]
fn parameters_are_served_and_settable() {
    let domain = common::unique_domain(0);
    let mut gc = common::quit_n5_control(domain, &["--ros-args", "-p", "decision_timeout:=1.5"])
        .spawn()
        .unwrap();
    let ctx = Context::with_options(ContextOptions::new().domain_id(domain)).unwrap();
    let mut node = ctx
        .new_node(
            NodeName::new("/", "param_probe").unwrap(),
            NodeOptions::new(),
        )
        .unwrap();
    let spinner = node.spinner().unwrap();
    std::thread::spawn(move || futures::executor::block_on(spinner.spin()));
    let qos = QosProfile::publisher_default().history(History::KeepLast { depth: 1 });
    let get = node
        .create_client::<GetParametersRequest, GetParametersResponse>(
            ServiceMapping::Enhanced,
            &Name::new("/ground_control", "get_parameters").unwrap(),
            &ServiceTypeName::new("rcl_interfaces", "GetParameters"),
            qos.clone(),
            qos.clone(),
        )
        .unwrap();
    let set = set_client(&mut node, qos);
    let rt = tokio::runtime::Builder::new_current_thread()
        .enable_all()
        .build()
        .unwrap();
    rt.block_on(async {
        let names: Vec<String> = [
            "decision_timeout",
            "stale_after",
            "policy",
            "uavs",
            "use_sim_time",
        ]
        .iter()
        .map(|s| s.to_string())
        .collect();
        let r = call(
            &node,
            &get,
            GetParametersRequest {
                names: names.clone(),
            },
        )
        .await;
        let v: Vec<ParameterValue> = r.values.into_iter().map(ParameterValue::from).collect();
        assert_eq!(v[0], ParameterValue::Double(1.5));
        assert_eq!(v[1], ParameterValue::Integer(3));
        assert_eq!(v[2], ParameterValue::String("policies/quit-n5.toml".into()));
        assert_eq!(
            v[3],
            ParameterValue::StringArray((1..=5).map(|k| format!("uav{k}")).collect())
        );
        assert_eq!(v[4], ParameterValue::Boolean(false));
        let req = |name: &str, value: ParameterValue| SetParametersRequest {
            parameter: vec![
                Parameter {
                    name: name.into(),
                    value,
                }
                .into(),
            ],
        };
        let ok = call(&node, &set, req("stale_after", ParameterValue::Integer(5))).await;
        assert!(ok.results[0].successful, "{}", ok.results[0].reason);
        let bad = call(
            &node,
            &set,
            req("decision_timeout", ParameterValue::Double(-1.0)),
        )
        .await;
        assert!(!bad.results[0].successful);
        assert!(bad.results[0].reason.contains("decision_timeout"));
        let ro = call(
            &node,
            &set,
            req("policy", ParameterValue::String("x.toml".into())),
        )
        .await;
        assert!(!ro.results[0].successful);
        assert!(
            ro.results[0].reason.contains("read-only"),
            "{}",
            ro.results[0].reason
        );
        let r = call(&node, &get, GetParametersRequest { names }).await;
        let v: Vec<ParameterValue> = r.values.into_iter().map(ParameterValue::from).collect();
        assert_eq!(v[1], ParameterValue::Integer(5));
        assert_eq!(
            v[0],
            ParameterValue::Double(1.5),
            "the refused value did not stick"
        );
        assert_eq!(v[2], ParameterValue::String("policies/quit-n5.toml".into()));
    });
    common::signal(&gc, 2);
    assert!(gc.wait().unwrap().success());
    let _ = gc.kill();
}

#[test]
fn parameter_services_answer_an_rmw_cyclonedds_client() {
    // With RMW_IMPLEMENTATION=rmw_cyclonedds_cpp (the system's middleware)
    // the services use rmw_cyclonedds' mapping: the request header in the
    // payload. tests/py/param_client.py is such a client, on Cyclone DDS.
    let domain = common::unique_domain(1);
    let gc = common::quit_n5_control(domain, &[])
        .env("RMW_IMPLEMENTATION", "rmw_cyclonedds_cpp")
        .spawn()
        .unwrap();
    let out = std::env::temp_dir().join(format!("uavreg-params-{}.json", std::process::id()));
    let client = common::py_peer(
        domain,
        "param_client.py",
        &["/ground_control".as_ref(), out.as_os_str()],
    )
    .output()
    .unwrap();
    common::signal(&gc, 2);
    let _ = gc.wait_with_output();
    assert!(
        client.status.success(),
        "{}",
        String::from_utf8_lossy(&client.stderr)
    );
    let r: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&out).unwrap()).unwrap();
    let _ = std::fs::remove_file(&out);
    common::check_param_replies(&r);
}

#[test]
fn an_epoch_period_set_during_a_run_waits_for_the_next_run() {
    // A stranger's one set_parameters of epoch_period in the middle of a
    // run used to change the epoch numbers of the run's stamps under it,
    // and the run was lost. Now the run goes on with its period, every UAV
    // commanded in every epoch, and the new value waits for the next run.
    let domain = common::unique_domain(2);
    let dir = tempfile::tempdir().unwrap();
    let fast = common::quit_n5_with(
        dir.path(),
        "fast.toml",
        "slot_s = 0.25\nmax_move_time_s = 0.225\nspeed_kmh = 2000.0\nhorizon = 8\n",
    );
    let gc = common::uavreg(
        domain,
        &[
            "ground-control",
            "--policy",
            common::BLIND_QUIT_N5,
            "--epoch-period",
            "0.25",
            "--quiet",
        ],
    )
    .spawn()
    .unwrap();
    let ctx = Context::with_options(ContextOptions::new().domain_id(domain)).unwrap();
    let mut node = ctx
        .new_node(NodeName::new("/", "stranger").unwrap(), NodeOptions::new())
        .unwrap();
    let spinner = node.spinner().unwrap();
    std::thread::spawn(move || futures::executor::block_on(spinner.spin()));
    let qos = QosProfile::publisher_default().history(History::KeepLast { depth: 1 });
    let set = set_client(&mut node, qos);
    let rt = tokio::runtime::Builder::new_current_thread()
        .enable_all()
        .build()
        .unwrap();
    rt.block_on(async {
        tokio::time::timeout(Duration::from_secs(20), set.wait_for_service(&node))
            .await
            .expect("the service appears");
    });
    let fleet = common::uavreg(
        domain,
        &[
            "fleet-sim",
            "--scenario",
            common::s(&fast),
            "--lockstep",
            "false",
            "--json",
            "--quiet",
        ],
    )
    .spawn()
    .unwrap();
    // Into the run (8 epochs of 0.25 s), then the change.
    std::thread::sleep(Duration::from_millis(1000));
    let r = rt.block_on(call(
        &node,
        &set,
        SetParametersRequest {
            parameter: vec![
                Parameter {
                    name: "epoch_period".into(),
                    value: ParameterValue::Double(0.5),
                }
                .into(),
            ],
        },
    ));
    assert!(r.results[0].successful, "{}", r.results[0].reason);
    let (ok, out, err) = common::finish(fleet, Duration::from_secs(60));
    common::signal(&gc, 2);
    let (gc_ok, _, gc_err) = common::finish(gc, Duration::from_secs(20));
    assert!(ok, "{err}");
    assert!(gc_ok, "{gc_err}");
    let run: serde_json::Value = serde_json::from_str(out.trim()).unwrap();
    let commands: Vec<usize> = serde_json::from_value(run["commands"].clone()).unwrap();
    assert_eq!(commands, vec![5; 8], "{err}\n{gc_err}");
    assert!(
        gc_err.contains("take effect when the next run starts"),
        "{gc_err}"
    );
}
