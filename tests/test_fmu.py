"""The drag FMU (docs/fmu.md): validated by fmpy, reproduces the drag code, needs no Python."""

import re
import shutil
import subprocess
import zipfile

import numpy as np
import pytest

from dctsync.cli import main
from dctsync.reflection import COMPONENTS, RPM, drag_at_synchroniser
from dctsync.transmission import reference_transmission

fmpy = pytest.importorskip("fmpy", reason="fmpy is the optional extra dctsync[fmu]: pip install 'dctsync[fmu]'")
from fmpy import simulate_fmu  # noqa: E402
from fmpy.validation import validate_fmu  # noqa: E402

from dctsync.fmu import Grid, MissingToolError, build_table, export  # noqa: E402
from dctsync.fmu.table import table_header  # noqa: E402

needs_gcc = pytest.mark.skipif(shutil.which("gcc") is None, reason="gcc is not installed (apt-get install gcc)")

SHIFT = "4-3"
#: A coarse grid so the test build stays small: 20-60 °C (inside the reference fluid's fitted 0-60 °C,
#: so no random point raises the flag), a 5 % / 0.05 N m bound, 3 anchors per axis.
COARSE = Grid(temperature_c=(20.0, 60.0), tolerance_fraction=0.05, tolerance_floor_nm=0.05, anchors=3,
              initial_temperature_step_c=20.0)
OUTPUTS = ["net_drag_nm", "absolute_drag_nm", "relative_drag_nm", *(f"{name}_nm" for name in COMPONENTS), "out_of_range"]


@pytest.fixture(scope="module")
def transmission():
    return reference_transmission()


@pytest.fixture(scope="module")
def table(transmission):
    return build_table(transmission, SHIFT, COARSE)


@pytest.fixture(scope="module")
def fmus(transmission, table, tmp_path_factory):
    if shutil.which("gcc") is None:
        pytest.skip("gcc is not installed (apt-get install gcc)")
    folder = tmp_path_factory.mktemp("fmu")
    return {version: export(transmission, SHIFT, folder / f"drag{version}.fmu", fmi_version=version, table=table)
            for version in (2, 3)}


def run(fmu_path, points, fmi_type=None):
    """Drive the FMU with input signals: each point held for two seconds, read one second in."""
    n = len(points["target_speed_rpm"])
    dtype = [("time", float), ("target_speed_rpm", float), ("sleeve_speed_rpm", float), ("oil_temperature_c", float),
             ("cone_torque_nm", float), ("target_cones_loaded", bool)]
    signal = np.zeros(2 * n, dtype=dtype)
    signal["time"] = np.arange(2 * n)
    for name, _ in dtype[1:]:
        signal[name] = np.repeat(points[name], 2)
    result = simulate_fmu(str(fmu_path), start_time=0.0, stop_time=2.0 * n, step_size=1.0, output_interval=1.0,
                          input=signal, output=OUTPUTS, fmi_type=fmi_type)
    return {name: np.interp(2.0 * np.arange(n) + 1.0, result["time"], result[name]) for name in OUTPUTS}


def reference(transmission, point):
    engaged, target = transmission.shift_pair(SHIFT)
    return drag_at_synchroniser(transmission, target, engaged, target_speed_rpm=point["target_speed_rpm"],
                                output_speed_rpm=point["sleeve_speed_rpm"], temperature_c=point["oil_temperature_c"],
                                cone_torque_nm=point["cone_torque_nm"], target_cone_film=not point["target_cones_loaded"])


def declared_excess(transmission, point):
    """Largest |element slip| over its declared validity limit at a point (above 1: outside)."""
    from dctsync.fmu.table import element_validity
    from dctsync.reflection import build_drag_model

    engaged, target = transmission.shift_pair(SHIFT)
    model = build_drag_model(transmission, target, engaged, point["sleeve_speed_rpm"] * RPM, point["oil_temperature_c"])
    slips = np.abs(model.dk * point["target_speed_rpm"] * RPM + model.dc)
    return max(slip / element_validity(model, e)[1] for e, slip in enumerate(slips))


def random_points(table, count, seed):
    rng = np.random.default_rng(seed)
    box = table.box
    return {"target_speed_rpm": rng.uniform(*box.target_speed_rpm, count),
            "sleeve_speed_rpm": rng.uniform(*box.sleeve_speed_rpm, count),
            "oil_temperature_c": rng.uniform(*box.temperature_c, count),
            "cone_torque_nm": rng.uniform(-40.0, 40.0, count),
            "target_cones_loaded": rng.random(count) < 0.5}


def point(points, i):
    return {name: values[i] for name, values in points.items()}


@pytest.mark.parametrize("version", [2, 3])
def test_fmpy_validation_finds_no_problems(fmus, version):
    assert validate_fmu(str(fmus[version].path)) == []


@needs_gcc
@pytest.mark.parametrize("version", [2, 3])
def test_fmu_reproduces_drag_within_the_bound_at_random_points(transmission, table, fmus, version):
    points = random_points(table, 60, seed=version)
    simulated = run(fmus[version].path, points)
    for i in range(60):
        expected = reference(transmission, point(points, i))
        bound = table.error_bound_nm(transmission, points["oil_temperature_c"][i])
        assert abs(simulated["net_drag_nm"][i] - expected.total_nm) <= bound
        # the flag follows the drag models' declared ranges (the clutch's slip limit binds in this box);
        # the FMU checks the limits of the neighbouring temperature nodes, so near a limit either is right
        excess = declared_excess(transmission, point(points, i))
        if excess < 0.95:
            assert simulated["out_of_range"][i] == 0
        elif excess > 1.05:
            assert simulated["out_of_range"][i] == 1
        # each part is interpolated by the same table: within the same bound
        assert abs(simulated["relative_drag_nm"][i] - expected.modes_nm["relative"]) <= bound
        assert abs(simulated["tooth_friction_nm"][i] - expected.components_nm["tooth_friction"]) <= bound


@needs_gcc
def test_fmi2_model_exchange_gives_the_co_simulation_values(table, fmus):
    # OpenModelica imports FMI 2.0 model exchange into Modelica models; the same binary serves both
    points = random_points(table, 8, seed=11)
    exchanged = run(fmus[2].path, points, fmi_type="ModelExchange")
    cosimulated = run(fmus[2].path, points, fmi_type="CoSimulation")
    for name in OUTPUTS:
        assert np.array_equal(exchanged[name], cosimulated[name])


@needs_gcc
def test_fmu_is_exact_at_grid_points(transmission, table, fmus):
    # anchors x temperature nodes are table points of every element: the drag code to rounding
    target, sleeve, temperature = np.meshgrid(table.anchors_target_speed_rpm, table.anchors_sleeve_speed_rpm,
                                              table.temperatures_c, indexing="ij")
    count = target.size
    points = {"target_speed_rpm": target.ravel(), "sleeve_speed_rpm": sleeve.ravel(), "oil_temperature_c": temperature.ravel(),
              "cone_torque_nm": np.linspace(-30.0, 30.0, count), "target_cones_loaded": np.arange(count) % 2 == 1}
    simulated = run(fmus[2].path, points)
    for i in range(count):
        expected = reference(transmission, point(points, i))
        scale = sum(abs(v) for v in expected.elements_nm.values()) + 1e-300
        assert simulated["net_drag_nm"][i] == pytest.approx(expected.total_nm, rel=0.0, abs=1e-9 * scale)
        for name in COMPONENTS:
            assert simulated[f"{name}_nm"][i] == pytest.approx(expected.components_nm[name], rel=0.0, abs=1e-9 * scale)


@needs_gcc
def test_out_of_box_inputs_raise_the_flag_and_are_clamped(table, fmus):
    box = table.box
    inside = {"target_speed_rpm": 1000.0, "sleeve_speed_rpm": 1500.0, "oil_temperature_c": 50.0}
    # at the top target speed the sleeve is at its top too: with the sleeve at 1500 rpm the clutch would slip
    # beyond its declared 5000 rpm there, which raises the flag as well
    top = dict(inside, sleeve_speed_rpm=box.sleeve_speed_rpm[1])
    cases = [dict(inside, oil_temperature_c=box.temperature_c[1] + 30.0), dict(inside, oil_temperature_c=box.temperature_c[1]),
             dict(top, target_speed_rpm=box.target_speed_rpm[1] * 2), dict(top, target_speed_rpm=box.target_speed_rpm[1]),
             dict(inside, sleeve_speed_rpm=-500.0), dict(inside, sleeve_speed_rpm=box.sleeve_speed_rpm[0]), inside]
    points = {name: np.array([case[name] for case in cases]) for name in inside}
    points.update(cone_torque_nm=np.zeros(len(cases)), target_cones_loaded=np.zeros(len(cases), dtype=bool))
    simulated = run(fmus[3].path, points)
    assert list(simulated["out_of_range"]) == [1, 0, 1, 0, 1, 0, 0]
    for outside in (0, 2, 4):  # the value at the box edge it was clamped to
        assert simulated["net_drag_nm"][outside] == simulated["net_drag_nm"][outside + 1]


@needs_gcc
@pytest.mark.parametrize("version", [2, 3])
def test_linux_binary_links_no_python(fmus, version, tmp_path):
    with zipfile.ZipFile(fmus[version].path) as archive:
        names = archive.namelist()
        binary = next(name for name in names if name.endswith(".so"))
        archive.extractall(tmp_path)
    needed = subprocess.run(["readelf", "-d", str(tmp_path / binary)], capture_output=True, text=True, check=True).stdout
    libraries = {line.split("[")[1].rstrip("]") for line in needed.splitlines() if "(NEEDED)" in line}
    assert libraries and libraries <= {"libc.so.6", "libm.so.6"}
    assert any(name.startswith("sources/drag_table.h") for name in names)


@needs_gcc
def test_shipped_sources_rebuild_with_a_plain_c_compiler(fmus, tmp_path):
    with zipfile.ZipFile(fmus[2].path) as archive:
        archive.extractall(tmp_path)
    sources = tmp_path / "sources"
    subprocess.run(["gcc", "-std=c99", "-shared", "-fPIC", "-I", str(sources), str(sources / "drag_core.c"),
                    str(sources / "fmi2_wrapper.c"), "-o", str(tmp_path / "rebuilt.so"), "-lm"], check=True)
    assert (tmp_path / "rebuilt.so").stat().st_size > 0


@needs_gcc
@pytest.mark.parametrize("version", [2, 3])
def test_fmpy_rebuilds_the_binary_from_the_shipped_sources(table, fmus, version, tmp_path):
    from fmpy.build import build_platform_binary

    folder = tmp_path / "unzipped"
    with zipfile.ZipFile(fmus[version].path) as archive:
        archive.extractall(folder)
    shutil.rmtree(folder / "binaries")
    build_platform_binary(str(folder))
    rebuilt = tmp_path / "rebuilt.fmu"
    with zipfile.ZipFile(rebuilt, "w") as archive:
        for path in folder.rglob("*"):
            if path.is_file():
                archive.write(path, path.relative_to(folder).as_posix())
    points = random_points(table, 4, seed=13)
    assert run(rebuilt, points)["net_drag_nm"] == pytest.approx(run(fmus[version].path, points)["net_drag_nm"], rel=1e-12)


@needs_gcc
def test_cli_builds_refuses_overwrite_and_names_missing_gcc(tmp_path, monkeypatch, capsys):
    grid = tmp_path / "grid.toml"
    grid.write_text("temperature_c = [30, 50]\ntolerance_fraction = 0.1\ntolerance_floor_nm = 0.1\nanchors = 2\n"
                    "initial_temperature_step_c = 20\n")
    out = tmp_path / "drag.fmu"
    with pytest.raises(SystemExit) as done:
        main(["fmu", SHIFT, "--out", str(out), "--grid", str(grid), "--fmi", "3"])
    assert done.value.code == 0
    assert "x86_64-linux" in capsys.readouterr().out
    before = out.read_bytes()
    with pytest.raises(SystemExit) as done:
        main(["fmu", SHIFT, "--out", str(out), "--grid", str(grid)])
    assert done.value.code == 2 and out.read_bytes() == before
    assert "--force" in capsys.readouterr().err
    monkeypatch.setattr(shutil, "which", lambda name: None)
    with pytest.raises(SystemExit) as done:
        main(["fmu", SHIFT, "--out", str(tmp_path / "other.fmu"), "--grid", str(grid)])
    assert done.value.code == 2
    assert "apt-get install gcc" in capsys.readouterr().err
    assert not (tmp_path / "other.fmu").exists()


@needs_gcc
def test_platforms_follow_the_compilers_present(transmission, table, monkeypatch, tmp_path):
    real_which = shutil.which
    cross = real_which("x86_64-w64-mingw32-gcc")
    if cross:  # the cross-compiler adds the win64 DLL
        built = export(transmission, SHIFT, tmp_path / "both.fmu", table=table)
        assert built.platforms == ["linux64", "win64"]
        assert any(name.endswith(".dll") for name in zipfile.ZipFile(built.path).namelist())
    monkeypatch.setattr(shutil, "which", lambda name: None if "mingw" in name else real_which(name))
    built = export(transmission, SHIFT, tmp_path / "linux.fmu", fmi_version=3, table=table)
    assert built.platforms == ["x86_64-linux"]
    assert not any(name.endswith(".dll") for name in zipfile.ZipFile(built.path).namelist())


@needs_gcc
def test_a_declared_validity_range_raises_the_flag(transmission, monkeypatch, tmp_path):
    import dctsync.fmu.table as tables

    # the hook: declare the open clutch valid only within 100 rpm of slip
    limit = 100.0 * RPM
    monkeypatch.setattr(tables, "element_validity",
                        lambda model, element: (-limit, limit) if model.names[element] == "open clutch" else (-np.inf, np.inf))
    small = Grid(temperature_c=(30.0, 50.0), tolerance_fraction=0.2, tolerance_floor_nm=0.2, anchors=2,
                 initial_temperature_step_c=20.0)
    built = export(transmission, SHIFT, tmp_path / "valid.fmu", table=build_table(transmission, SHIFT, small))
    from dctsync.reflection import build_drag_model

    engaged, target = transmission.shift_pair(SHIFT)
    model = build_drag_model(transmission, target, engaged, 1500.0 * RPM, 40.0)
    locked = model.locked_speed / RPM  # zero clutch slip; slip = ratio x (locked - target speed)
    points = {"target_speed_rpm": np.array([locked, locked + 50.0 / model.target_ratio, locked + 500.0]),
              "sleeve_speed_rpm": np.full(3, 1500.0), "oil_temperature_c": np.full(3, 40.0),
              "cone_torque_nm": np.zeros(3), "target_cones_loaded": np.zeros(3, dtype=bool)}
    assert list(run(built.path, points)["out_of_range"]) == [0, 0, 1]


def test_grid_outside_the_fluid_range_is_refused(transmission):
    with pytest.raises(ValueError, match="temperature_c .*validity range"):
        build_table(transmission, SHIFT, Grid(temperature_c=(-60.0, 40.0)))


def test_missing_gcc_raises_before_any_work(transmission, monkeypatch, tmp_path):
    monkeypatch.setattr(shutil, "which", lambda name: None)
    with pytest.raises(MissingToolError, match="apt-get install gcc"):
        export(transmission, SHIFT, tmp_path / "drag.fmu")


def test_grid_lines_sit_at_the_kinks(transmission, table):
    from dctsync.drag.clutch import _clutch_film_radius_flow_limited_kernel
    from dctsync.reflection import BEARING_RAMP_SPEED, build_drag_model

    engaged, target = transmission.shift_pair(SHIFT)
    clutch = table.names.index("open clutch")
    for j, temperature in enumerate(table.temperatures_c):
        for e, name in enumerate(table.names):
            slips = table.nodes[e][j].slips[0]
            if "needle" in name or "support" in name:  # the bearing's smooth step ends at +-10 rpm
                for end in (BEARING_RAMP_SPEED, -BEARING_RAMP_SPEED):
                    if slips[0] < end < slips[-1]:
                        assert end in slips
        node = table.nodes[clutch][j]
        assert node.sleeve.size > 1  # the corrected clutch's drum turns with the engine: a table per sleeve node
        onsets = 0
        for k, sleeve in enumerate(node.sleeve):
            # the corrected clutch's full film stops filling the gap (r_q < r_o) right after a grid line
            p = build_drag_model(transmission, target, engaged, sleeve, temperature).params[0]
            slips = node.slips[k]
            radius = [_clutch_film_radius_flow_limited_kernel(s, p[0], p[1], p[2], p[4] / p[3], p[5], p[6], p[10],
                                                              p[12]) for s in slips]
            receding = [i for i, r in enumerate(radius) if r < p[1]]
            if receding and receding[0] > 0:
                onsets += 1
                assert radius[receding[0] - 1] == p[1] and slips[receding[0] - 1] in node.features[k]
        assert onsets > 0


@needs_gcc
def test_declared_validity_ranges_raise_the_flag(transmission, tmp_path):
    # the clutch's declared slip limit (5000 rpm; the gap Reynolds limit is higher at 40 °C) and the
    # fluid's fitted 0-60 °C: below 0 °C the three-point Vogel fit extrapolates
    from dctsync.drag.clutch import VALIDITY

    small = Grid(temperature_c=(-10.0, 50.0), tolerance_fraction=0.2, tolerance_floor_nm=0.2, anchors=2,
                 initial_temperature_step_c=30.0)
    built = export(transmission, SHIFT, tmp_path / "valid.fmu", table=build_table(transmission, SHIFT, small))
    engaged, target = transmission.shift_pair(SHIFT)
    ratio = transmission.gear(target).ratio  # with the sleeve at rest the clutch slip is ratio x target speed
    limit = VALIDITY["slip_rpm"][1]
    points = {"target_speed_rpm": np.array([0.9, 1.1, 0.5, 0.5]) * limit / ratio,
              "sleeve_speed_rpm": np.zeros(4), "oil_temperature_c": np.array([40.0, 40.0, 5.0, -5.0]),
              "cone_torque_nm": np.zeros(4), "target_cones_loaded": np.zeros(4, dtype=bool)}
    assert list(run(built.path, points)["out_of_range"]) == [0, 1, 0, 1]


@pytest.mark.parametrize("temperature", [10.0, 60.0])
def test_element_validity_is_the_limit_dctsync_validity_reports(transmission, temperature):
    # the FMU's per-element slip limit is where dctsync.validity starts to report the clutch
    from dctsync.fmu.table import element_validity
    from dctsync.reflection import build_drag_model
    from dctsync.validity import validity_checks

    engaged, target = transmission.shift_pair(SHIFT)
    model = build_drag_model(transmission, target, engaged, 1500.0 * RPM, temperature)
    clutch = model.names.index("open clutch")
    low, high = element_validity(model, clutch)
    assert low == -high and 0.0 < high <= 5000.0 * RPM
    dk, dc = model.dk[clutch], model.dc[clutch]
    starts = np.array([(0.99 * high - dc) / dk, (1.01 * high - dc) / dk])
    checks = validity_checks(transmission, model, temperature, starts)
    # the correlations' ranges; a shift's viscous-heating flag (the Nahme number, docs/models.md) is not a slip
    # range of the FMU's table
    flagged = np.logical_or.reduce([broken for reason, broken in checks.items()
                                    if reason.startswith("open clutch") and "Nahme" not in reason])
    assert list(flagged) == [False, True]


@needs_gcc
def test_paper_variant_exports_and_matches_its_own_drag(transmission, tmp_path):
    paper = transmission.with_values({"model_variant": "paper"})
    grid = Grid(temperature_c=(30.0, 50.0), tolerance_fraction=0.05, tolerance_floor_nm=0.05, anchors=2,
                initial_temperature_step_c=20.0)
    paper_table = build_table(paper, SHIFT, grid)
    clutch = paper_table.names.index("open clutch")
    assert all(node.sleeve.size == 1 for node in paper_table.nodes[clutch])  # Yuan's film ignores the drum
    built = export(paper, SHIFT, tmp_path / "paper.fmu", table=paper_table)
    points = random_points(paper_table, 30, seed=21)
    simulated = run(built.path, points)
    for i in range(30):
        case = point(points, i)
        expected = reference(paper, case).total_nm
        assert abs(simulated["net_drag_nm"][i] - expected) <= paper_table.error_bound_nm(paper, case["oil_temperature_c"])
    # it is the paper's own drag: the corrected model's differs by more than the bound
    corrected = [reference(transmission, point(points, i)).total_nm for i in range(30)]
    assert max(abs(simulated["net_drag_nm"] - corrected)) > max(paper_table.error_bound_nm(paper, t) for t in (30.0, 50.0))


def test_bad_grid_file_names_its_field(tmp_path, capsys):
    grid = tmp_path / "grid.toml"
    grid.write_text("tolerance_fraction = -1.0\n")
    with pytest.raises(SystemExit) as done:
        main(["fmu", SHIFT, "--out", str(tmp_path / "drag.fmu"), "--grid", str(grid)])
    assert done.value.code == 2
    assert "tolerance_fraction" in capsys.readouterr().err
    assert not (tmp_path / "drag.fmu").exists()


# ----------------------------------------------------------------------------- bounded work


def test_a_huge_grid_is_refused_before_any_tabulating_with_its_estimate(transmission, monkeypatch):
    import dctsync.fmu.table as tables

    monkeypatch.setattr(tables._Elements, "node", lambda *args: pytest.fail("tabulated a node of a refused grid"))
    huge = Grid(tolerance_fraction=1e-9, tolerance_floor_nm=1e-6)  # a bound of 1e-6 N m over the whole default box
    for allow_large, limit in ((False, tables.MAX_TABLE_PAIRS), (True, tables.HARD_TABLE_PAIRS)):
        with pytest.raises(tables.GridTooLarge) as refused:
            build_table(transmission, SHIFT, huge, allow_large=allow_large)
        message = str(refused.value)
        found = re.search(r"asks for about ([\d,]+) \(slip, torque\) pairs at about (\d+) temperature nodes "
                          r"\(a [\d.]+ (MB|GB) C header, [\d.]+ (MB|GB) of memory to build it\), more than the ([\d,]+) allowed",
                          message)
        assert found, message
        assert int(found.group(1).replace(",", "")) > limit and int(found.group(5).replace(",", "")) == limit
        assert ("--allow-large" in message) != allow_large and "\n" not in message


@pytest.mark.parametrize("grid, message", [
    # 1.9e11 initial temperature nodes once asked numpy for 1.4 TiB (a MemoryError traceback)
    (Grid(initial_temperature_step_c=1e-9), "initial_temperature_step_c = 1e-09: gives more than 400 temperature nodes "
                                            "over -40 to 150 °C, the most a table holds; use at least 0.48 °C"),
])
def test_a_grid_asking_for_absurd_work_is_refused_naming_its_field(transmission, grid, message):
    from dctsync.fmu import GridError

    with pytest.raises(GridError) as refused:
        build_table(transmission, SHIFT, grid)
    assert str(refused.value) == message


def test_a_grid_box_beyond_the_speeds_it_may_name_is_refused_when_it_is_made():
    # a 1e9 rpm box was once accepted and tabulated; the grid refuses it as it is read, naming the range
    from pydantic import ValidationError

    with pytest.raises(ValidationError, match=r"target_speed_rpm[\s\S]*two numbers from -20000 to 20000 rpm"):
        Grid(target_speed_rpm=(0.0, 1e9))


@needs_gcc
def test_cli_refuses_a_huge_grid_in_one_line_and_writes_nothing(tmp_path, capsys):
    grid = tmp_path / "grid.toml"
    grid.write_text("tolerance_fraction = 1e-9\ntolerance_floor_nm = 1e-6\n")
    with pytest.raises(SystemExit) as done:
        main(["fmu", SHIFT, "--out", str(tmp_path / "drag.fmu"), "--grid", str(grid)])
    errors = [line for line in capsys.readouterr().err.splitlines() if line.startswith("error:")]
    assert done.value.code == 2 and len(errors) == 1 and "more than the 2,000,000 allowed" in errors[0]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["grid.toml"]


def test_a_bound_the_sleeve_nodes_cannot_meet_is_refused_at_the_first_node(transmission, monkeypatch):
    # The grid of issue 25: tolerance_fraction 1e-9 leaves the 0.01 N m floor as the bound, which the open clutch's
    # table cannot meet within its 200 sleeve nodes; the temperature bisection once ran past 300 s and 518 MB on it.
    import dctsync.fmu.table as tables

    built = []
    node = tables._Elements.node
    monkeypatch.setattr(tables._Elements, "node", lambda self, t: built.append(t) or node(self, t))
    grid = Grid(temperature_c=(39.0, 41.0), tolerance_fraction=1e-9)
    # (on the first reproduction's clutches, where the issue found it: a steady full 1 L/min, whose drag is larger)
    from dctsync.cooling import FIRST_REPRODUCTION_CLUTCHES

    with pytest.raises(tables.GridTooLarge) as refused:
        build_table(transmission.with_values(FIRST_REPRODUCTION_CLUTCHES), SHIFT, grid)
    message = str(refused.value)
    assert built == [39.0]  # refused at the first temperature node
    found = re.fullmatch(r"tolerance_floor_nm = 0.01: the table cannot meet its error bound of 0.01 N m at 39 °C: the "
                         r"open clutch's table, at its limit of 200 sleeve nodes, still errs by ([\d.]+) N m \(([\d.]+) "
                         r"times the bound\); raise tolerance_floor_nm to at least ([\d.]+), or narrow sleeve_speed_rpm",
                         message)
    assert found, message
    assert float(found.group(1)) > tables.TEMPERATURE_SHARE * 0.01 and float(found.group(2)) > 1.0
    # the floor it names can be met
    lines = []
    table = build_table(transmission.with_values(FIRST_REPRODUCTION_CLUTCHES), SHIFT,
                        Grid(temperature_c=(39.0, 41.0), tolerance_fraction=1e-9, tolerance_floor_nm=float(found.group(3))),
                        progress=lines.append)
    assert lines[0].startswith("tabulating about ") and lines[0].endswith("(estimate)")
    assert f"{table.n_values:,} (slip, torque) pairs" in lines[-1]


def test_the_estimate_is_within_a_factor_of_two_of_the_built_table(transmission, table):
    from dctsync.fmu import estimate_table

    estimate = estimate_table(transmission, SHIFT, COARSE)
    assert 0.5 <= estimate.pairs / table.n_values <= 2.0
    assert 0.5 <= estimate.temperature_nodes / table.temperatures_c.size <= 2.0
    assert 0.5 <= estimate.header_bytes / len(table_header(table)) <= 2.0  # the header it states, likewise


def test_a_table_growing_past_twice_its_limit_stops(transmission, monkeypatch):
    import dctsync.fmu.table as tables

    # an estimate far too low: the build itself stops at twice the limit (4,000 pairs here)
    monkeypatch.setattr(tables, "estimate_table", lambda *args: tables.TableEstimate(pairs=1000, temperature_nodes=3,
                                                                                     sleeve_nodes=1))
    monkeypatch.setattr(tables, "MAX_TABLE_PAIRS", 2000)
    with pytest.raises(tables.GridTooLarge, match=r"the table passed 4,000 \(slip, torque\) pairs at [0-9] temperature "
                                                  r"nodes, though it was estimated at 1,000"):
        build_table(transmission, SHIFT, COARSE)


@needs_gcc
def test_an_export_that_cannot_be_written_keeps_the_old_fmu(transmission, table, tmp_path, monkeypatch):
    import errno

    from dctsync._files import WriteError

    out = tmp_path / "drag.fmu"
    out.write_bytes(b"an FMU that works")
    write = zipfile.ZipFile.write

    def full_disk(self, *args, **kwargs):
        write(self, *args, **kwargs)
        raise OSError(errno.ENOSPC, "No space left on device")

    monkeypatch.setattr(zipfile.ZipFile, "write", full_disk)
    with pytest.raises(WriteError) as failed:
        export(transmission, SHIFT, out, table=table, force=True)
    assert failed.value.filename == str(out)
    assert out.read_bytes() == b"an FMU that works" and sorted(p.name for p in tmp_path.iterdir()) == ["drag.fmu"]


C_HOST = r"""
#include <dlfcn.h>
#include <stdio.h>
#include <stdlib.h>
#include "fmi2Functions.h"
static void logger(fmi2ComponentEnvironment e, fmi2String name, fmi2Status s, fmi2String category, fmi2String message, ...) {
    (void)e; (void)name; (void)s; (void)category; fprintf(stderr, "%s\n", message);
}
#define LOAD(type, name) type *name = (type *)dlsym(library, #name); if (!name) return 3
int main(int argc, char **argv) {
    void *library = dlopen(argv[1], RTLD_NOW);
    fmi2CallbackFunctions callbacks = {logger, calloc, free, NULL, NULL};
    fmi2ValueReference inputs[4] = {1, 2, 3, 4}, output = 10;
    fmi2Real values[4], drag;
    fmi2Component c;
    int i;
    if (!library || argc != 7) return 2;
    {
        LOAD(fmi2InstantiateTYPE, fmi2Instantiate); LOAD(fmi2SetupExperimentTYPE, fmi2SetupExperiment);
        LOAD(fmi2EnterInitializationModeTYPE, fmi2EnterInitializationMode);
        LOAD(fmi2ExitInitializationModeTYPE, fmi2ExitInitializationMode); LOAD(fmi2SetRealTYPE, fmi2SetReal);
        LOAD(fmi2DoStepTYPE, fmi2DoStep); LOAD(fmi2GetRealTYPE, fmi2GetReal); LOAD(fmi2FreeInstanceTYPE, fmi2FreeInstance);
        c = fmi2Instantiate("host", fmi2CoSimulation, argv[2], "", &callbacks, fmi2False, fmi2False);
        if (!c) return 4;
        for (i = 0; i < 4; i++) values[i] = atof(argv[3 + i]);
        if (fmi2SetupExperiment(c, fmi2False, 0.0, 0.0, fmi2False, 0.0) || fmi2EnterInitializationMode(c)
            || fmi2ExitInitializationMode(c) || fmi2SetReal(c, inputs, 4, values) || fmi2DoStep(c, 0.0, 1e-3, fmi2True)
            || fmi2GetReal(c, &output, 1, &drag)) return 5;
        printf("%.17g\n", drag);
        fmi2FreeInstance(c);
    }
    return 0;
}
"""


@needs_gcc
def test_fmu_runs_in_a_c_host_without_python(transmission, table, fmus, tmp_path):
    import re

    with zipfile.ZipFile(fmus[2].path) as archive:
        archive.extractall(tmp_path)
    guid = re.search(r'guid="([^"]+)"', (tmp_path / "modelDescription.xml").read_text()).group(1)
    (tmp_path / "host.c").write_text(C_HOST)
    subprocess.run(["gcc", "-std=c99", "-I", str(tmp_path / "sources"), str(tmp_path / "host.c"), "-o", str(tmp_path / "host"),
                    "-ldl"], check=True)
    binary = next((tmp_path / "binaries" / "linux64").glob("*.so"))
    points = random_points(table, 3, seed=5)
    for i in range(3):
        case = point(points, i)
        case["target_cones_loaded"] = False
        arguments = [str(case[name]) for name in ("target_speed_rpm", "sleeve_speed_rpm", "oil_temperature_c", "cone_torque_nm")]
        # an empty environment: no PATH, no PYTHONPATH, no virtualenv
        done = subprocess.run([str(tmp_path / "host"), str(binary), guid, *arguments], env={}, capture_output=True,
                              text=True, check=True)
        expected = reference(transmission, case).total_nm
        assert abs(float(done.stdout) - expected) <= table.error_bound_nm(transmission, case["oil_temperature_c"])
