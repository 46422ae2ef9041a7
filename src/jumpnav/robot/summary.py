"""A summary of the robot's figures, computed from the compiled MuJoCo model and the params."""

from __future__ import annotations

import mujoco
import numpy as np

from jumpnav.robot.lumped import PlanarParams
from jumpnav.robot.mjcf import build_scene_model
from jumpnav.robot.params import JOINTS, RobotParams, max_payload_kg


def robot_summary(params: RobotParams) -> dict:
    """Masses (from MuJoCo's compiled model), limits and standing height, as plain types."""
    model = build_scene_model(params)
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, model.key("home").id)
    mujoco.mj_forward(model, data)
    trunk = model.body("trunk").id
    lp = PlanarParams.from_robot(params)
    return {
        "total_mass_kg": float(np.sum(model.body_mass)),
        "body_mass_kg": params.body.mass_kg,
        "payload_kg": params.payload.mass_kg,
        "max_payload_kg": round(max_payload_kg(params), 2),
        "standing_height_m": float(data.xpos[trunk][2]),
        "com_height_m": float(data.subtree_com[trunk][2]),
        "leg_length_m": params.leg_length_m,
        "planar_pitch_inertia_kgm2": lp.trunk.iyy_kgm2,
        "joints": {
            j: {
                "torque_max_nm": params.torque_max(j),
                "speed_full_torque_rad_s": params.speed_at_full_torque(j),
                "speed_zero_torque_rad_s": params.speed_at_zero_torque(j),
                "speed_limit_rad_s": params.limits.speed_max(j),
                "range_rad": list(params.limits.range(j)),
                "gear_ratio": params.rotor.gear_ratio(j),
                "armature_kgm2": params.rotor.reflected_inertia(j),
            }
            for j in JOINTS
        },
        "source": params.source,
    }


def format_summary(s: dict) -> str:
    lines = [
        "MIT Mini Cheetah (jumpnav model)",
        f"  total mass        {s['total_mass_kg']:.3f} kg  (payload {s['payload_kg']:.2f} kg, "
        f"at most {s['max_payload_kg']:.1f} kg)",
        f"  standing height   {s['standing_height_m']:.3f} m (trunk origin), COM {s['com_height_m']:.3f} m",
        f"  leg length        {s['leg_length_m']:.3f} m",
        "  joint   torque   full-torque   zero-torque   speed limit   range",
    ]
    for j, v in s["joints"].items():
        lo, hi = v["range_rad"]
        lines.append(
            f"  {j:<6} {v['torque_max_nm']:5.1f} Nm  {v['speed_full_torque_rad_s']:6.1f} rad/s  "
            f"{v['speed_zero_torque_rad_s']:6.1f} rad/s  {v['speed_limit_rad_s']:6.1f} rad/s  [{lo:+.2f}, {hi:+.2f}] rad"
        )
    lines.append(f"  parameters from   {s['source']}")
    return "\n".join(lines)
