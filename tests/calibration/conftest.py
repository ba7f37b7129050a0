"""Shared by the calibration tests: a small headless calibration (simulated operator, tiny sizes), its
re-training for another hand, and a dataset recorded with it."""

import pytest

from lerobot_anydexrt.calibration.settings import CalibrationSettings

SMALL = dict(
    anchor_count=3,
    contact_repeats=2,
    capture_window_s=0.3,
    explore_min_samples=60,
    explore_target_voxels=10,
    explore_max_s=10.0,
    train_epochs=2,
    train_points_per_epoch=2048,
    robot_table_size=4000,
    progress=False,
)


def small_settings(**overrides) -> CalibrationSettings:
    return CalibrationSettings(**{**SMALL, **overrides})


def make_teleop(calibration_dir, teleop_id="op1", **overrides):
    from lerobot_anydexrt.teleoperators.anydexrt_manus import AnyDexRTManus, AnyDexRTManusConfig

    config = AnyDexRTManusConfig(
        **{
            "id": teleop_id,
            "calibration_dir": calibration_dir,
            "glove": "sim",
            "tracker": "sim",
            "default_retargeter": True,  # calibrated by the tests themselves
            **overrides,
        }
    )
    config.calibration = small_settings()
    return AnyDexRTManus(config)


@pytest.fixture(scope="session")
def calibrated(tmp_path_factory):
    """One headless calibration run through the teleoperator's calibrate(): (teleop, folder)."""
    from lerobot_anydexrt.calibration.session import calibrate_teleoperator
    from lerobot_anydexrt.calibration.store import calibration_folder

    calib_dir = tmp_path_factory.mktemp("calib")
    teleop = make_teleop(calib_dir)
    calibrate_teleoperator(teleop)
    return teleop, calibration_folder(calib_dir, "op1")


FPS = 30
EPISODES = (36, 30)
REPO = "local/rerun"


@pytest.fixture(scope="session")
def allegro_artifact(calibrated):
    """The calibration re-trained for the Allegro hand (no new capture), stored in it."""
    from lerobot_anydexrt.calibration.retrain import retrain_calibration
    from lerobot_anydexrt.retarget.training import TrainConfig

    _, folder = calibrated
    return retrain_calibration(
        folder, "allegro", TrainConfig(epochs=1, points_per_epoch=2048, robot_table_size=3000, progress=False)
    )


@pytest.fixture(scope="session")
def recorded(calibrated, tmp_path_factory):
    """A dataset recorded as lerobot-record's loop does it (observation, teleop action, send_action,
    add_frame), one continuous session on a stepped clock, with the calibrated artifact: (root, folder)."""
    from lerobot.datasets.lerobot_dataset import LeRobotDataset
    from lerobot.utils.feature_utils import build_dataset_frame, hw_to_dataset_features

    from lerobot_anydexrt.calibration.sim import VirtualClock
    from lerobot_anydexrt.robots.anydexrt_flexiv_wuji import AnyDexRTFlexivWuji, AnyDexRTFlexivWujiConfig

    teleop_src, folder = calibrated
    teleop = make_teleop(teleop_src.calibration_dir, "op1")
    clock = VirtualClock()
    teleop.clock = clock
    robot = AnyDexRTFlexivWuji(AnyDexRTFlexivWujiConfig(id="rec_robot"))
    features = {
        **hw_to_dataset_features(robot.observation_features, "observation"),
        **hw_to_dataset_features(robot.action_features, "action"),
    }
    root = tmp_path_factory.mktemp("ds") / "src"
    ds = LeRobotDataset.create(REPO, FPS, features, root=root, robot_type=robot.name, use_videos=False)
    robot.connect()
    teleop.connect()
    k = 0
    for episode, n in enumerate(EPISODES):
        for _ in range(n):
            clock.now = k / FPS + 1e-6
            obs = robot.get_observation()
            action = teleop.get_action()
            robot.send_action(action)
            ds.add_frame(
                {
                    **build_dataset_frame(ds.features, obs, "observation"),
                    **build_dataset_frame(ds.features, action, "action"),
                    "task": f"task {episode}",
                }
            )
            k += 1
        ds.save_episode()
    ds.finalize()
    teleop.disconnect()
    robot.disconnect()
    return root, folder
