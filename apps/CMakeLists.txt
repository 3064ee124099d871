# programs (vcore-sim) defined here
