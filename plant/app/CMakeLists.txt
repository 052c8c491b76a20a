# bldc-plant, the emulator process: written in the next step.
