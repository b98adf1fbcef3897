"""Scripted baseline policies for cliffbot.

:class:`BehaviorController` is the behavior-based controller of Mumm et al. (2004), section 4,
one module per behavior of Fig. 3:

======================  ===================================================================
module                  role
======================  ===================================================================
waypoint_navigation     the top behavior: one control step of the whole hierarchy
communicate             the team state shared by radio at 10 Hz (a snapshot per step)
velocity_sync           winch speeds from the measured velocity (eq. 2 with eq. 18's signs)
avoid_singularities     static-force check; halt, anchors retreat paying out (Fig. 4)
haul                    winches follow the filtered desired velocity when the wheels stall
maintain_safe_heading   forbidden headings from the workspace map
avoid_tether_catch      catch detection, obstacle estimate, sub-goals, potential field (Fig. 5)
motion_to_goal          position from the tethers (Appendix), heading membership to the goal
fusion                  product of memberships, centre-of-gravity defuzzification (Fig. 6)
arbitration             Avoid Singularities > Haul > fused output, then Velocity Sync
anchor_placement        section 6's sensitivity rules (optional)
======================  ===================================================================

Helpers: ``params`` (every gain and threshold, and the a priori :class:`TeamConfig`),
``headings`` (the heading grid), ``estimation`` (filters and angle calibration),
``tether_geometry`` (corners and sweeps), ``controller`` (the SB3-style team policy),
``decentralised`` (:class:`~baselines.decentralised.DecentralisedController`: each robot of the
PettingZoo env runs the controller on its own sensors and the radio's team state).
"""

from baselines.controller import BehaviorController, ControllerPolicy
from baselines.params import Params, TeamConfig

__all__ = ["BehaviorController", "ControllerPolicy", "Params", "TeamConfig"]
