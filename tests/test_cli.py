"""python -m sb3_options: the README's main job."""

import pytest

from sb3_options.__main__ import main


def test_trains_and_prints_its_evaluation(capsys, tmp_path):
    main(["--timesteps", "64", "--n-eval-episodes", "2", "--no-progress-bar", "--save", str(tmp_path / "m.zip")])
    out = capsys.readouterr().out
    assert "OptionCritic (flexible) on CartPole-v1: 2048 steps" in out
    assert "deterministic evaluation over 2 episodes:" in out
    assert (tmp_path / "m.zip").exists()


@pytest.mark.parametrize(
    "argv, message",
    [
        (["--env", "Nope-v0"], "--env Nope-v0"),
        (["--timesteps", "0"], "--timesteps must be >= 1"),
        (["--variant", "best"], "invalid choice: 'best'"),
    ],
)
def test_bad_arguments(argv, message, capsys):
    with pytest.raises(SystemExit) as error:
        main(argv)
    assert error.value.code == 2
    assert message in capsys.readouterr().err
