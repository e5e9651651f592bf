"""The default design point of the recovery law and of the pilot model: the
paper's Fig. 4 case, one definition for both."""
import math

#: Default design point: the paper's Fig. 4 case (V [m/s], phi [rad], gamma [rad]).
DESIGN_POINT = (35.0, math.radians(40.0), math.radians(-11.5))
