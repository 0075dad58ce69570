description: Least-effort push (min ∫F_leg² dt) giving a mean CoM X speed 0.03 m/s above the no-push stroke
extends: skate-push-max-distance
task: min-effort
