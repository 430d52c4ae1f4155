# Paper eq. (28): the orientation angle theta of the environment about the normal of its front
# face is known, so the two models share its cosine and sine.
name: paper-ex4-known-angle
models: [paper-Cprime, paper-D]
given:
  p3: q3
  p4: q4
source: "paper eq. (28)"
