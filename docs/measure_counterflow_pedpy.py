"""Measures a recorded counterflow with PedPy, as a pedestrian-dynamics researcher would: the
classic density and the mean speed in the corridor's middle (x 3-7 m, the full 2 m width),
over the frames with at least 1 person/m² there, beside Weidmann's (1993) speed at that density.

    agewalk scenario counterflow --seed 1 --record DIR
    python3 docs/measure_counterflow_pedpy.py DIR [DIR ...]

Needs PedPy (`pip install pedpy`, checked with 1.5.1).
"""

import math
import pathlib
import sys
import warnings

import pedpy

warnings.filterwarnings("ignore")


def main():
    for directory in sys.argv[1:]:
        traj = pedpy.load_trajectory_from_txt(
            trajectory_file=pathlib.Path(directory) / "trajectories.txt"
        )
        area = pedpy.MeasurementArea([(3, -1), (7, -1), (7, 1), (3, 1)])
        density = pedpy.compute_classic_density(traj_data=traj, measurement_area=area)
        speed = pedpy.compute_individual_speed(
            traj_data=traj,
            frame_step=15,
            speed_calculation=pedpy.SpeedCalculation.BORDER_SINGLE_SIDED,
        )
        mean = pedpy.compute_mean_speed_per_frame(
            traj_data=traj, measurement_area=area, individual_speed=speed
        )
        both = density.merge(mean, on="frame", how="inner")
        busy = both[both["density"] >= 1.0]
        rho, v = busy["density"].mean(), busy["speed"].mean()
        weidmann = 1.34 * (1.0 - math.exp(-1.913 * (1.0 / rho - 1.0 / 5.4)))
        print(
            f"{directory}: {len(busy)} frames at >= 1 /m2; density {rho:.2f} /m2, "
            f"speed {v:.2f} m/s; Weidmann {weidmann:.2f} m/s at v0 1.34"
        )


if __name__ == "__main__":
    main()
