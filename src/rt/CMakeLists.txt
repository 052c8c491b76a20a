# Real-time primitives (bldc::rt): written in the next step.
