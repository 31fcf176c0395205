"""The methods the paper compares FLBBINN with, built from its description of them:
Chi et al.'s feature matrix (`chi`) and Yuan et al.'s frozen Gaussian-mixture model
(`yuan`). Both join features by geometry alone (the straight segment clear of the
obstacles grown by the robot's radius, no activity ring), which is what the paper's
eq. (18) discussion and its Table III set FLBBINN against."""
