"use strict";
// YASGUI, unchanged, pointed at this service's SPARQL 1.1 Protocol endpoint.
(function () {
  const Yasgui = window.Yasgui.default || window.Yasgui;
  const endpoint = new URL("/sparql", window.location.href).href;
  document.getElementById("endpoint").textContent = endpoint;
  window.yasgui = new Yasgui(document.getElementById("yasgui"), {
    requestConfig: { endpoint, method: "POST" },
    copyEndpointOnNewTab: true,
    persistenceId: "intero-yasgui",
  });
})();
