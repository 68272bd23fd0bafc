"""The paper's numbers, in one place.

Every constant cites where it appears in Tutuko, Nurmaini et al. [1]_. Units are the
package's internal units (pixels, seconds, radians) unless the name says otherwise; rpm and
degrees appear only where the paper states a fuzzy domain in those units.

References
----------
.. [1] B. Tutuko, S. Nurmaini, Saparudin, G. F. Fitriana, "Enhancement of Non-Holonomic
   Leader-Follower Formation Using Interval Type-2 Fuzzy Logic Controller".

Examples
--------
>>> from formation import constants
>>> constants.SENSOR_MAX_RANGE_PX
300.0
>>> round(constants.ROBOT_RADIUS_PX, 1)
17.5
"""

import math

#: Revolutions per minute in one radian per second: rpm = rad/s * 60 / (2 pi) (the paper
#: gives turn rates in rpm, Figs 10-11; the simulator turns in rad/s).
RAD_S_TO_RPM: float = 60.0 / (2.0 * math.pi)

#: Simulation scale: 1 cm in the real environment is 1.8 pixels (Section 4).
PX_PER_CM: float = 1.8

#: The walls bound a 500 x 450 pixel area (Section 4).
WORLD_WIDTH_PX: float = 500.0
#: The area's height (Section 4).
WORLD_HEIGHT_PX: float = 450.0

#: Range sensors read at most 300 px; "nothing nearer" reads 300 (Section 4).
SENSOR_MAX_RANGE_PX: float = 300.0

#: Three ultrasonic sensors, front, left and right, 30 degrees apart (Section 4).
SENSOR_SPACING_RAD: float = math.radians(30.0)

#: The robot is a circle of 35 px diameter, "or 25 cm" (Section 4; 35 px / 1.8 is 19.4 cm,
#: the paper's 25 cm does not follow from its own scale, see "Assumptions and errata").
ROBOT_DIAMETER_PX: float = 35.0
#: Half the robot's diameter.
ROBOT_RADIUS_PX: float = ROBOT_DIAMETER_PX / 2.0

#: Initial robot position and heading (Section 4.1): (100, 300) px, 0 degrees.
START_XY_PX: tuple[float, float] = (100.0, 300.0)
#: Initial robot heading (Section 4.1): 0 degrees, along +x.
START_HEADING_RAD: float = 0.0

#: Fuzzy output domains (Section 3): velocity 0-400 rpm, steering -180..180 degrees.
VELOCITY_DOMAIN_RPM: tuple[float, float] = (0.0, 400.0)
#: Fuzzy steering output domain (Section 3): -180..180 degrees.
STEERING_DOMAIN_DEG: tuple[float, float] = (-180.0, 180.0)

#: Fuzzy input domain: a range reading in pixels, 0 to the sensor's maximum.
RANGE_DOMAIN_PX: tuple[float, float] = (0.0, SENSOR_MAX_RANGE_PX)

#: Reference (cruising) velocity of the IT2 controller the paper reports (Section 3), px/s.
REFERENCE_VELOCITY_IT2_PX_S: float = 9.16
#: Reference (cruising) velocity of the type-1 controller the paper reports (Section 3), px/s.
REFERENCE_VELOCITY_T1_PX_S: float = 8.99

#: "The number of data recorded is 300 data" (Section 4.1).
PAPER_RECORDED_SAMPLES: int = 300
