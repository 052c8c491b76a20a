# bldc-drive, the drive server: written in the next step.
