server:
  auth: none
  operators:
    - {name: bob, ke}: x
