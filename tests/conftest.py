"""Fixtures shared by the suite (helpers that are not fixtures live in tests/helpers.py)."""

import json
import os
import re
import shutil
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

from scene_ir import Diffuse, replace, snyder2005  # noqa: E402
from tests.helpers import FAILURES  # noqa: E402
from tests.third_party import threejs, usd_dcc  # noqa: E402
from tests.third_party.trimesh_writer import write_trimesh_glb  # noqa: E402

# Light bakes made by CLI runs in the tests go to a scratch folder, not the user's cache.
os.environ.setdefault("SCENE_IR_CACHE", str(Path(__import__("tempfile").mkdtemp(prefix="scene-ir-cache-"))))


#: Fixtures that start something a marker names: a test that uses one must carry that marker.
_FIXTURE_MARKERS = {"threejs_out": "browser", "viewer": "browser", "bench": "browser"}


#: Tests that repeat what a representative in `make test-fast` already checks (another format, size, value or
#: bad input of the same kind): marked ``slow`` here, in one table, so that the fast suite keeps one of each
#: kind and `make test` still runs them all. Node-id prefixes; the representative kept is in the comment.
SECOND_CASES = (
    # colour (#25, #29): one representative of each kind stays in test-fast
    "tests/test_colour_reference.py::test_spectral_white_furnace_per_channel[Y]",  # [X]
    "tests/test_colour_reference.py::test_spectral_white_furnace_per_channel[Z]",
    "tests/test_colour_reference.py::test_our_integrators_render_colour[env1",  # [env0-stimuluspath]
    "tests/hard/test_colour_analytic.py::test_spectral_patch_under_a_point_light[sampled",  # [blackbody]
    "tests/test_preview_colour.py::test_coloured_room_preview_writes_an_xyz_bundle[rgb]",  # read_bundle tests
    "tests/test_preview_colour.py::test_lms_of_a_spectral_scene_has_luminance",  # test_colour_results' LMS
    "tests/test_formats_colour.py::test_coloured_scenes_round_trip_exactly[rgb-.gltf]",  # [rgb-.glb]
    "tests/test_formats_colour.py::test_coloured_scenes_round_trip_exactly[spectral-.glb]",  # [spectral-.usda]
    "tests/test_formats_colour.py::test_coloured_scenes_round_trip_exactly[spectral-.gltf]",
    "tests/test_formats_colour.py::test_a_foreign_coloured_usd_imports_colour_and_colour_temperature",  # glb's
    "tests/test_display_colour.py::test_decoded_xyz_matches_intended_in_gamut[gamma1",  # [2.2-10], [2.2-16]
    "tests/test_display_colour.py::test_bad_colour_display_is_one_line_naming_the_field[1",  # [0-bit_depth]
    "tests/test_display_colour.py::test_cli_refuses_a_bad_colour_display_in_one_line",  # the one-line units
    "tests/test_display_colour.py::test_write_display_colour_images_and_gamut_record[8]",  # [16]
    "tests/test_colour_results.py::test_colour_bundle_round_trip[channels1]",  # [channels0]
    "tests/test_comparison_response_colour.py::test_bad_reflectance_is_one_line[args",  # test_parse_reflectance
    "tests/test_chromatic_builders.py::test_dry_runs_list_the_conditions_and_write_nothing",  # test_study's dry run
    "tests/test_viewer_colour.py::test_schema_validates_colour_and_grey_viewer_json",  # test_viewer_contract's
    "tests/test_viewer_colour.py::test_cli_export_baked_writes_colour",  # the baked glb test below
    "tests/test_viewer_colour.py::test_colour_baked_glb_is_valid_and_carries_the_exact_rgb[spectral]",  # [rgb]
    "tests/test_viewer_colour.py::test_viewer_refuses_lms_and_mixed_colour_rooms_in_one_line",  # preview's refusal
    "tests/test_preview_colour.py::test_coloured_room_preview_writes_an_xyz_bundle[spectral]",  # flat spectral
    "tests/test_preview_colour.py::test_colour_bake_cache_round_trip",  # test_bake's cache round trip
    "tests/test_colour_results.py::test_cli_compare_of_two_colour_bundles_prints_delta_e",  # the render CLI's
    "tests/test_stereo.py::test_a_single_shifted_camera_in_usd_and_gltf",  # test_gltf_writes_both_eyes_poses...
    "tests/test_stereo.py::test_cli_export_prints_the_stereo_approximation",  # test_usd_eye_cameras_project...
    "tests/test_stereo.py::test_disparity_from_the_id_maps[size4",  # [size0-0.3-6.0]
    "tests/test_stereo.py::test_stereo_file_round_trips_with_its_rig[.usda]",  # [.glb]
    "tests/test_stereo.py::test_cli_render_writes_one_full_bundle_per_eye",  # test_mitsuba_eye_lands_where...
    "tests/test_stereo.py::test_cli_mono_render_keeps_its_file_names",  # test_cli.py::test_render_outputs
    "tests/test_stereo.py::test_cli_snyder2005_stereo_options",  # the rig's validation tests
    "tests/test_conflict.py::test_exports_keep_and_record_it",  # test_cli_conflict_flag
    "tests/test_plastic_rectangles.py::test_cli_export_baked_plastic_floor",  # test_kind_matrix's cells
    "tests/test_study_experiments.py::test_dry_run_lists_the_conditions_and_writes_nothing",  # test_study's dry run
    "tests/test_study_experiments.py::test_two_designs_of_one_name_are_refused",  # test_bad_design_one_line...
    "tests/hard/test_exact_values.py::test_exact_zeros_and_reflectances_after_round_trip[.usda]",  # [.glb]
    "tests/test_gltf_usd.py::test_round_trip_within_float32[.usda]",  # [.glb]
    "tests/test_gltf_usd.py::test_usd_import_uses_content",  # test_import_third_party's USD imports
    "tests/test_import_third_party.py::test_dcc_usd_stage_imports_to_the_builders_room",  # the Blender USD import
    "tests/test_import_third_party.py::test_trimesh_file_spheres_are_recognised",  # test_recognize's spheres
    "tests/test_import_third_party.py::test_blender_glb_imports",  # test_blender_usd_imports...
    "tests/test_import_third_party.py::test_dcc_usd_bad_variants_are_refused_in_one_line[metal",  # [nonplanar]
    "tests/test_import_third_party.py::test_dcc_usd_bad_variants_are_refused_in_one_line[no_camera",
    "tests/test_import_third_party.py::test_dcc_usd_bad_variants_are_refused_in_one_line[not_grid",
    "tests/test_import_sandbox.py::test_usd_dependency_leaving_the_folder_is_refused[subLayers",  # [-def ...]
    "tests/test_import_sandbox.py::test_external_buffer_beside_the_file_is_read",  # the round trips of .gltf
    "tests/test_import_sandbox.py::test_gltf_uri_leaving_the_folder_is_refused[%2e",  # [../../../../etc/passwd]
    "tests/test_import_sandbox.py::test_gltf_uri_leaving_the_folder_is_refused[/etc",
    "tests/test_import_sandbox.py::test_gltf_uri_leaving_the_folder_is_refused[file",
    "tests/test_import_sandbox.py::test_gltf_uri_leaving_the_folder_is_refused[sub",
    "tests/test_study.py::test_bad_design_one_line_naming_the_key[edit4",  # [edit0]
    "tests/test_tiers.py::test_study_cli_refuses_unknown_tier",  # test_unknown_tier_is_one_line
    "tests/test_cli.py::test_export_xml",  # test_mitsuba's XML tests
    "tests/test_cli.py::test_import_bad_file_exit_2[.usda]",  # [.glb]
    "tests/test_cli.py::test_bad_input_exit_2_one_line_no_output[bad_variant]",  # [nan], [broken], [missing]
    "tests/test_cli.py::test_bad_input_exit_2_one_line_no_output[bad_ext]",
    "tests/test_cli.py::test_bad_input_exit_2_one_line_no_output[no_args]",
    "tests/test_cli.py::test_bad_input_exit_2_one_line_no_output[unwritable]",
    "tests/test_comparison_response.py::test_synthesis_matches_direct_render[0.9]",  # [0.3]
    "tests/test_comparison_response.py::test_synthesis_matches_direct_render[0.05]",
    "tests/test_import_fuzz.py::test_cli_on_mutated_files[quad.usda",  # [quad.glb-3]
    "tests/hard/test_bad_input.py::test_every_command_rejects_bad_scenes[export_glb",  # [validate], [render]
    "tests/hard/test_bad_input.py::test_every_command_rejects_bad_scenes[export_usda",
    "tests/hard/test_bad_input.py::test_every_command_rejects_bad_scenes[export_xml",
    "tests/hard/test_bad_input.py::test_every_command_rejects_bad_scenes[preview",
    "tests/hard/test_bad_input.py::test_every_command_rejects_bad_scenes[compare",
    "tests/hard/test_bad_input.py::test_other_bad_input[args3]",  # [args0], [args5]
    "tests/hard/test_bad_input.py::test_other_bad_input[args7]",
    "tests/hard/test_bad_input.py::test_other_bad_input[args8]",
    "tests/hard/test_bad_input.py::test_other_bad_input[args9]",
    "tests/test_stereo.py::test_mitsuba_eye_lands_where_the_id_map_says[right]",  # [left]
    "tests/test_import_edge_cases.py::test_broken_glb_is_refused_in_one_line_by_the_cli[yfov_0]",  # [index_view]
    "tests/test_import_sandbox.py::test_broken_usd_prints_one_line",  # test_broken_usd_names_prim_and_field
    "tests/test_cli.py::test_every_error_of_a_file_listed[export]",  # [validate]
    "tests/test_cli.py::test_every_error_of_a_file_listed[render]",
    "tests/hard/test_coplanar.py::test_preview_keeps_showing_the_patch[0.01]",  # its other gaps
    "tests/test_gltf_usd.py::test_gltf_validator_can_fail",  # test_formats_kinds's validator checks
)


def pytest_collection_modifyitems(config, items):
    """Mark :data:`SECOND_CASES` slow, and refuse a test that starts Chromium through a fixture without the
    ``browser`` marker, so that ``make test-fast`` (``-m "not slow and not browser and not dask"``) never starts
    a browser by accident."""
    for item in items:
        if item.nodeid.startswith(SECOND_CASES):
            item.add_marker(pytest.mark.slow)
    bad = [
        f"{item.nodeid} (fixture {f!r} needs @pytest.mark.{m})"
        for item in items
        for f, m in _FIXTURE_MARKERS.items()
        if f in getattr(item, "fixturenames", ()) and item.get_closest_marker(m) is None
    ]
    if bad:
        raise pytest.UsageError("tests without the marker their fixtures need:\n  " + "\n  ".join(bad))


@pytest.fixture(scope="session")
def room():
    """The default Snyder room, unchanged (512²)."""
    return snyder2005()


@pytest.fixture(scope="session")
def small_room():
    """The default room at 64² (small renders keep the suite fast)."""
    return snyder2005(width=64, height=64, spp=64)


@pytest.fixture
def failure_dir(request):
    """Where this test's render comparison writes its images if it fails (``test-failures/<test id>/``, removed
    when the test starts, so what is there is always its latest failure). Nothing is written when it passes."""
    nodeid = request.node.nodeid.removeprefix("tests/").replace(".py::", "__")
    d = FAILURES / re.sub(r"[^\w.-]+", "_", nodeid).strip("_")
    shutil.rmtree(d, ignore_errors=True)
    return d


@pytest.fixture(scope="session")
def small_room_ref(small_room):
    """Path-traced reference of ``small_room``: 512 spp in 16 batches (shared by the bake and viewer tests)."""
    import exporters.mitsuba as em

    return em.render_reference(small_room, spp=512, batches=16, notice=lambda m: None)


# --------------------------------------------------------------------------- files written by other tools
# (tests/third_party/): made once per session, used by the writers' own tests and the importer's.


def _linear_colour_room(room):
    """The room with the standard patch at reflectance 0.5 (the default room's uniform values are all 1)."""
    shapes = tuple(replace(s, material=Diffuse(reflectance=0.5)) if s.name == "standard" else s for s in room.shapes)
    return replace(room, shapes=shapes)


@pytest.fixture(scope="session")
def threejs_out(room, tmp_path_factory):
    """Every three.js variant (plus "linear_color", a 0.5 patch) from one headless-Chromium run: (paths, report)."""
    paths, report = threejs.all_variants(
        room, tmp_path_factory.mktemp("threejs"), {"linear_color": _linear_colour_room(room)}
    )
    print(
        f"three.js r{report['three']}: {report['wall_s']:.2f} s for {len(paths)} files "
        f"(browser start to page ready {report['launch_ms'] / 1000:.2f} s), console {report['console']}"
    )
    return paths, report


@pytest.fixture(scope="session")
def trimesh_out(room, tmp_path_factory):
    d = tmp_path_factory.mktemp("trimesh")
    return write_trimesh_glb(room, d / "room.glb"), write_trimesh_glb(room, d / "raw.glb", raw_emissive=True)


@pytest.fixture(scope="session")
def usd_out(room, tmp_path_factory):
    d = tmp_path_factory.mktemp("usd")
    out = {v: usd_dcc.write_dcc_usd(room, d / f"{v}.usda", variant=v) for v in usd_dcc.VARIANTS}
    out["y_up_m"] = usd_dcc.write_dcc_usd(room, d / "y_up_m.usdc", up_axis="Y", meters_per_unit=1.0)
    return out


@pytest.fixture
def record(request):
    """A test's measured numbers, appended to $SCENE_IR_RECORD (JSON lines) when it is set; nothing otherwise."""

    def _record(**values):
        path = os.environ.get("SCENE_IR_RECORD")
        if path:
            with open(path, "a") as f:
                f.write(json.dumps({"test": request.node.nodeid, **values}, default=float) + "\n")

    return _record
