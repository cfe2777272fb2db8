detector:
  params: {[x]: 1}
