// Gaussian-process regression lives here (see include/riskmpc/learning/).
namespace riskmpc {}
