# Drivers (bldc::drivers): written in the next step.
