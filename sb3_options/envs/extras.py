"""Which extra of sb3-options installs the dependency of a gymnasium environment (MuJoCo, Box2D)."""

#: gymnasium entry-point prefix -> extra of sb3-options that installs the dependency
EXTRAS = {
    "gymnasium.envs.mujoco": "mujoco",
    "gymnasium.envs.box2d": "box2d",
}


def missing_extra_hint(env_id: str) -> str | None:
    """
    :param env_id: A registered gymnasium id
    :return: the install command of the sb3-options extra that provides ``env_id``'s dependency, if any
    """
    import gymnasium as gym

    try:
        entry_point = str(gym.spec(env_id).entry_point)
    except Exception:
        return None
    for prefix, extra in EXTRAS.items():
        if entry_point.startswith(prefix):
            return f'To use {env_id} with sb3-options, install its extra: pip install "sb3-options[{extra}]"'
    return None
