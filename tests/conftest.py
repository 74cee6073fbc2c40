import os

import pytest

os.environ.setdefault("SLAMNAV_PROFILE", "quick")


@pytest.fixture(autouse=True)
def _one_torch_thread():
    """One intra-op torch thread in every test: reproducible bits, and no OpenMP
    oversubscription under pytest-xdist. torch is imported only if the test already did."""
    import sys
    torch = sys.modules.get("torch")
    if torch is None:
        yield
        return
    n = torch.get_num_threads()
    torch.set_num_threads(1)
    yield
    torch.set_num_threads(n)


#: Tests that take over ~10 s, marked ``slow`` (``make test-fast`` = ``pytest -m "not slow"``).
#: Each entry: test function → (its slowest case, all its cases), seconds, measured with
#: ``--durations=0 -n 2`` on the 2-core machine under a load average of about 12,
#: so idle times are several times shorter. Parametrised functions are marked as a whole.
SLOW = {
    'tests/test_book.py::test_book_builds_with_zero_warnings_and_every_notebook_executed': (278, 278),
    'tests/test_book.py::test_pages_render_offline_in_headless_chromium': (43, 116),
    'tests/test_experiments.py::test_each_experiment_runs_end_to_end_and_writes_its_tables': (32, 94),
    'tests/test_experiments.py::test_interrupted_sweep_completes_only_what_was_missing': (19, 19),
    'tests/test_experiments.py::test_local_and_ray_backends_give_identical_metrics': (177, 177),
    'tests/test_faults.py::test_evaluate_with_a_bad_target_count_exits_2_and_touches_nothing': (26, 49),
    'tests/test_faults.py::test_failed_init_from_leaves_no_run_directory': (18, 18),
    'tests/test_faults.py::test_no_readable_checkpoint_says_so_and_changes_nothing': (19, 19),
    'tests/test_faults.py::test_reevaluating_with_other_settings_keeps_the_first_evaluation_and_json_is_strict': (110, 110),
    'tests/test_faults.py::test_resume_with_a_different_config_names_the_fields': (17, 17),
    'tests/test_faults.py::test_resume_with_more_episodes_extends_the_run_and_its_config': (41, 41),
    'tests/test_faults.py::test_signal_during_training_checkpoints_and_prints_the_resume_command': (95, 146),
    'tests/test_faults.py::test_unreadable_checkpoint_falls_back_to_the_previous_one': (61, 119),
    'tests/test_rl_ddpg.py::test_ddpg_learns_pendulum': (75, 75),
    'tests/test_rl_dqn.py::test_dqn_learns_cartpole': (302, 302),
    'tests/test_sim2real_algorithm9.py::test_a_rerun_replaces_the_whole_result': (14, 14),
    'tests/test_sim2real_algorithm9.py::test_quick_profile_runs_end_to_end_and_writes_its_metrics': (23, 23),
    'tests/test_sim2real_difference.py::test_default_gap_corrected_prediction_beats_the_simulator_on_held_out_data': (15, 15),
    'tests/test_slam_engines.py::test_engines_agree_on_the_whole_lap_and_at_1_cm': (16, 31),
    'tests/test_slam_rbpf.py::test_long_run_weights_stay_finite_and_same_seed_gives_same_estimate': (14, 14),
    'tests/test_slam_rbpf.py::test_scans_are_processed_only_after_enough_motion_and_pose_follows_odometry': (57, 57),
    'tests/test_train.py::test_bad_config_exit_status_of_the_command': (32, 32),
    'tests/test_train.py::test_existing_run_is_not_overwritten_without_resume': (88, 88),
    'tests/test_train.py::test_missing_config_and_run_dir_exit_2': (51, 51),
    'tests/test_train.py::test_quick_run_writes_documented_files': (19, 34),
    'tests/test_train.py::test_same_seed_same_metrics_different_seed_differs': (16, 16),
    'tests/test_train.py::test_sigkill_and_resume_equals_an_uninterrupted_run': (199, 199),
    'tests/test_viz_figures.py::test_cli_bad_input_exits_2_naming_the_problem': (23, 23),
    'tests/test_viz_figures.py::test_cli_on_a_run_dir_writes_every_figure': (24, 24),
    'tests/test_viz_figures.py::test_cli_on_a_sweep_dir_writes_the_thesis_figures': (28, 28),
    'tests/test_viz_figures.py::test_every_figure_type_from_a_tiny_sweep_without_matplotlib': (154, 154),
    'tests/test_viz_meshcat.py::test_headless_chromium_renders_an_embedded_scene': (28, 28),
}


def pytest_collection_modifyitems(config, items):
    for item in items:
        if item.nodeid.split("[")[0] in SLOW:
            item.add_marker(pytest.mark.slow)
