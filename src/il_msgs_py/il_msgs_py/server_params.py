"""Every number of the soccer server model (../shared/spec/rcssserver-model.md), as parameters.

Part of the contract because, as the real server sends its server_param to every client at connection,
players need the same numbers as the simulator (decays, kickable distance, power rates) to predict motion.
Defaults are rcssserver 19's, except the view cone (normal = 90 degrees, as in the 1999 server the paper
used). Nothing in the simulator uses a literal where one of these belongs. No ROS import.
"""
from __future__ import annotations

from dataclasses import dataclass, field

from .field import FieldGeometry


@dataclass(frozen=True)
class ServerParams:
    """The soccer server's physical, sensing and refereeing parameters."""

    field: FieldGeometry = field(default_factory=FieldGeometry)
    # objects
    ball_size: float = 0.085
    ball_decay: float = 0.94
    ball_rand: float = 0.05
    ball_speed_max: float = 3.0
    ball_accel_max: float = 2.7
    player_size: float = 0.3
    player_decay: float = 0.4
    player_rand: float = 0.1
    player_speed_max: float = 1.05
    player_accel_max: float = 1.0
    kick_power_rate: float = 0.027
    dash_power_rate: float = 0.006
    kickable_margin: float = 0.7
    inertia_moment: float = 5.0
    kick_rand: float = 0.1
    maxpower: float = 100.0
    minpower: float = -100.0
    max_dash_power: float = 100.0
    min_dash_power: float = 0.0
    maxmoment: float = 180.0
    minmoment: float = -180.0
    maxneckmoment: float = 180.0
    minneckmoment: float = -180.0
    maxneckang: float = 90.0
    minneckang: float = -90.0
    side_dash_rate: float = 0.4
    back_dash_rate: float = 0.7
    # goalie catch (rcssserver: catchable_area_l/w, inside its own penalty area, during play_on)
    catchable_area_l: float = 1.2
    catchable_area_w: float = 1.0
    goalie_unum: int = 1
    # stamina
    stamina_max: float = 8000.0
    stamina_inc_max: float = 45.0
    stamina_capacity: float = 130600.0
    recover_dec_thr: float = 0.3
    recover_dec: float = 0.002
    recover_min: float = 0.5
    effort_dec_thr: float = 0.3
    effort_dec: float = 0.005
    effort_min: float = 0.6
    effort_inc_thr: float = 0.6
    effort_inc: float = 0.01
    # sensing
    view_width_narrow: float = 45.0
    view_width_normal: float = 90.0
    view_width_wide: float = 180.0
    view_interval_narrow: int = 1
    view_interval_normal: int = 2
    view_interval_wide: int = 3
    visible_distance: float = 3.0
    unum_far_length: float = 20.0
    unum_too_far_length: float = 40.0
    team_far_length: float = 40.0
    team_too_far_length: float = 60.0
    quantize_step: float = 0.1
    quantize_step_l: float = 0.01
    dist_quantize: float = 0.1
    dir_quantize: float = 1.0
    dir_chg_quantize: float = 0.1
    dist_chg_quantize: float = 0.02
    body_speed_quantize: float = 0.01
    say_msg_size: int = 10
    audio_cut_dist: float = 50.0
    # referee
    half_time: int = 3000
    halves: int = 2
    kick_off_wait: int = 1
    after_goal_wait: int = 50
    drop_ball_time: int = 200
    set_play_clearance: float = 9.15
    corner_kick_margin: float = 1.0

    @property
    def kickable_distance(self) -> float:
        return self.player_size + self.ball_size + self.kickable_margin

    def view_width(self, mode: int) -> float:
        return (self.view_width_narrow, self.view_width_normal, self.view_width_wide)[mode]

    def view_interval(self, mode: int) -> int:
        return (self.view_interval_narrow, self.view_interval_normal, self.view_interval_wide)[mode]
