/* flypath map page: pan (drag), zoom (wheel, about the pointer; Fit), legend toggles, and a
   readout of the route segment under the pointer and of the pointer's position. Plain script,
   no library, no network: everything it needs is in the page (#flypath-data). */
(function () {
  "use strict";

  var data = JSON.parse(document.getElementById("flypath-data").textContent);
  var svg = document.getElementById("map");
  var world = document.getElementById("world");
  var highlight = document.getElementById("highlight");
  var readout = document.getElementById("readout");
  var pointer = document.getElementById("pointer");
  var strip = document.getElementById("strip");          // a 3-D route's altitude profile
  var stripHl = document.getElementById("strip-hl");
  var home = svg.getAttribute("data-home").split(" ").map(Number);
  var view = home.slice();
  var hidden = {};        // route index -> true while its legend box is unticked
  var pinned = null;      // {r, s} of a clicked segment, kept until the next click
  var drag = null;        // {x, y, view} at the start of a drag
  var HIT_PX = 8;         // how near (screen pixels) the pointer must be to a segment
  var MARKER_PX = {start: 6, goal: 6, stop: 4, detection: 5};
  var SAMPLES = 24;       // points per segment for the hit test
  var HINT = "drag: pan \u00b7 wheel: zoom \u00b7 hover a route: its segment \u00b7 click: pin";

  // each segment sampled once (world metres), with its bounding box, for the hit test
  var polylines = data.routes.map(function (route) {
    return route.ctrl.map(function (c) {
      var pts = [], box = [Infinity, Infinity, -Infinity, -Infinity];
      for (var i = 0; i <= SAMPLES; i++) {
        var t = i / SAMPLES, a = (1 - t) * (1 - t) * (1 - t), b = 3 * (1 - t) * (1 - t) * t;
        var d = 3 * (1 - t) * t * t, e = t * t * t;
        var x = a * c[0] + b * c[2] + d * c[4] + e * c[6];
        var y = a * c[1] + b * c[3] + d * c[5] + e * c[7];
        pts.push([x, y]);
        box = [Math.min(box[0], x), Math.min(box[1], y), Math.max(box[2], x), Math.max(box[3], y)];
      }
      return {pts: pts, box: box};
    });
  });

  function pxPerMetre() {
    var m = world.getScreenCTM();
    return m ? Math.abs(m.a) || 1 : 1;
  }

  function toWorld(clientX, clientY, element) {
    var m = element.getScreenCTM();
    if (!m) return null;
    var p = svg.createSVGPoint();
    p.x = clientX;
    p.y = clientY;
    return p.matrixTransform(m.inverse());
  }

  function sizeMarkers() {
    var k = pxPerMetre();
    var dots = document.querySelectorAll("circle.marker");
    for (var i = 0; i < dots.length; i++) {
      var px = 4;
      for (var cls in MARKER_PX) {
        if (dots[i].classList.contains(cls)) px = MARKER_PX[cls];
      }
      dots[i].setAttribute("r", String(px / k));
    }
    var outline = document.querySelector("use.obstacles");  // a 1 px outline at every zoom
    if (outline) outline.style.strokeWidth = String(1 / k);
  }

  function setView(v) {
    view = v;
    svg.setAttribute("viewBox", v.join(" "));
    sizeMarkers();
  }

  function nearest(p) {
    var tol = HIT_PX / pxPerMetre(), best = null, bestD = tol * tol;
    for (var r = 0; r < polylines.length; r++) {
      if (hidden[r]) continue;
      for (var s = 0; s < polylines[r].length; s++) {
        var seg = polylines[r][s], b = seg.box;
        if (p.x < b[0] - tol || p.x > b[2] + tol || p.y < b[1] - tol || p.y > b[3] + tol) continue;
        for (var i = 1; i < seg.pts.length; i++) {
          var d = distance2(p, seg.pts[i - 1], seg.pts[i]);
          if (d <= bestD) {  // '<=': of overlapping routes, the one drawn last (on top)
            bestD = d;
            best = {r: r, s: s};
          }
        }
      }
    }
    return best;
  }

  function distance2(p, a, b) {
    var dx = b[0] - a[0], dy = b[1] - a[1], L = dx * dx + dy * dy;
    var t = L > 0 ? ((p.x - a[0]) * dx + (p.y - a[1]) * dy) / L : 0;
    t = Math.max(0, Math.min(1, t));
    var ex = a[0] + t * dx - p.x, ey = a[1] + t * dy - p.y;
    return ex * ex + ey * ey;
  }

  function metres(x, digits) {
    return x.toFixed(digits === undefined ? 2 : digits) + " m";
  }

  function describe(hit) {
    var route = data.routes[hit.r], s = hit.s, k = route.kmax[s], c = route.clear[s];
    var what = {route: "planned route", flight: "flown route", plan: "abandoned plan"};
    var lines = [
      route.label + " \u2014 " + (what[route.kind] || route.kind) + " (" + route.source + ")",
      "segment " + s + " of " + route.len.length + ": " + metres(route.len[s]) + ", at " +
        metres(route.s0[s], 1) + " to " + metres(route.s0[s] + route.len[s], 1),
      "max curvature " + k.toFixed(4) + " 1/m" +
        (k > 1e-9 ? " (radius " + metres(1 / k, 1) + ")" : " (straight)"),
      "clearance " + (c < 0 ? "\u2014 (no obstacles)" : metres(c)) + " (sampled)"
    ];
    if (route.alt) {
      var a = route.alt[s];
      lines.push("altitude " + (a[1] - a[0] < 0.005 ? metres(a[0], 1) :
        a[0].toFixed(1) + "\u2013" + metres(a[1], 1)) + " above the ground");
    }
    var whole = "route " + metres(route.length_m);
    if (route.flight_time_s !== null) whole += ", flight time " + route.flight_time_s.toFixed(1) + " s";
    if (route.min_clearance_m !== null) whole += ", clearance " + metres(route.min_clearance_m, 3) + " (exact)";
    lines.push(whole);
    if (route.summary3d) lines.push(route.summary3d);
    return lines.join("\n");
  }

  function markStrip(hit) {  // the segment's stretch of the profile strip, shaded
    if (!stripHl) return;
    var route = hit ? data.routes[hit.r] : null;
    if (!route || !route.strip) {
      stripHl.classList.add("hidden");
      return;
    }
    var k = data.strip.width / data.strip.smax;
    stripHl.setAttribute("x", String(route.s0[hit.s] * k));
    stripHl.setAttribute("width", String(Math.max(route.len[hit.s] * k, 0.5)));
    stripHl.classList.remove("hidden");
  }

  function show(hit) {
    markStrip(hit);
    if (!hit) {
      readout.hidden = true;
      readout.textContent = "";
      highlight.setAttribute("d", "");
      return;
    }
    var path = document.querySelector('.seg[data-r="' + hit.r + '"][data-s="' + hit.s + '"]');
    highlight.setAttribute("d", path ? path.getAttribute("d") : "");
    readout.textContent = describe(hit) + (pinned ? "\n(pinned: click elsewhere to release)" : "");
    readout.hidden = false;
  }

  function geoAt(x, y) {
    var g = data.geo;
    if (!g || g.error) return null;
    var u = (x - g.mid[0]) / g.half[0], v = (y - g.mid[1]) / g.half[1];
    if (Math.abs(u) > 1.05 || Math.abs(v) > 1.05) return null;  // the fit holds on the map
    var lon = 0, lat = 0;
    for (var k = 0; k < g.powers.length; k++) {
      var t = Math.pow(u, g.powers[k][0]) * Math.pow(v, g.powers[k][1]);
      lon += g.lon[k] * t;
      lat += g.lat[k] * t;
    }
    return {lat: lat, lon: lon};
  }

  function showPointer(p) {
    if (!p) {
      pointer.textContent = HINT;
      return;
    }
    var text = "x " + metres(p.x) + ", y " + metres(p.y);
    var ll = geoAt(p.x, p.y);
    if (ll) text += " \u00b7 lat " + ll.lat.toFixed(7) + ", lon " + ll.lon.toFixed(7);
    pointer.textContent = text;
  }

  svg.addEventListener("pointerdown", function (ev) {
    if (ev.button !== 0) return;
    drag = {x: ev.clientX, y: ev.clientY, view: view.slice(), moved: false};
    svg.setPointerCapture(ev.pointerId);
  });

  svg.addEventListener("pointermove", function (ev) {
    if (drag) {
      var dx = ev.clientX - drag.x, dy = ev.clientY - drag.y;
      if (Math.abs(dx) + Math.abs(dy) > 3) drag.moved = true;
      if (drag.moved) {
        var m = svg.getScreenCTM(), k = m ? Math.abs(m.a) || 1 : 1;
        svg.classList.add("dragging");
        setView([drag.view[0] - dx / k, drag.view[1] - dy / k, drag.view[2], drag.view[3]]);
      }
    }
    var p = toWorld(ev.clientX, ev.clientY, world);
    showPointer(p);
    if (!pinned && p && !(drag && drag.moved)) show(nearest(p));
  });

  svg.addEventListener("pointerup", function (ev) {
    if (drag && !drag.moved) {  // a click: pin the segment under the pointer, or release
      var p = toWorld(ev.clientX, ev.clientY, world);
      var hit = p ? nearest(p) : null;
      pinned = hit;
      show(hit);
    }
    drag = null;
    svg.classList.remove("dragging");
  });

  svg.addEventListener("pointerleave", function () {
    showPointer(null);
    if (!pinned && !drag) show(null);
  });

  svg.addEventListener("wheel", function (ev) {
    ev.preventDefault();
    var m = svg.getScreenCTM();
    if (!m) return;
    var p = svg.createSVGPoint();
    p.x = ev.clientX;
    p.y = ev.clientY;
    p = p.matrixTransform(m.inverse());
    var unit = ev.deltaMode === 1 ? 16 : ev.deltaMode === 2 ? 400 : 1;
    var f = Math.exp(-ev.deltaY * unit * 0.002);  // > 1: zoom in
    var w = view[2] / f, h = view[3] / f;
    if (w < home[2] * 1e-4 || w > home[2] * 20) return;
    setView([p.x - (p.x - view[0]) / f, p.y - (p.y - view[1]) / f, w, h]);
  }, {passive: false});

  function stripHit(ev) {  // the segment at the pointer's distance of the first shown 3-D
    var box = strip.getBoundingClientRect();  // route that reaches it
    var d = Math.max(0, (ev.clientX - box.left) / (box.width || 1) * data.strip.smax);
    for (var r = 0; r < data.routes.length; r++) {
      var route = data.routes[r];
      if (hidden[r] || !route.strip) continue;
      for (var s = 0; s < route.len.length; s++) {
        if (d <= route.s0[s] + route.len[s]) return {r: r, s: s};
      }
    }
    return null;
  }

  if (strip) {
    strip.addEventListener("pointermove", function (ev) {
      if (!pinned) show(stripHit(ev));
    });
    strip.addEventListener("pointerleave", function () {
      if (!pinned) show(null);
    });
    strip.addEventListener("click", function (ev) {
      pinned = stripHit(ev);
      show(pinned);
    });
  }

  document.getElementById("fit").addEventListener("click", function () {
    setView(home.slice());
  });

  var boxes = document.querySelectorAll("#legend input[data-r]");
  for (var i = 0; i < boxes.length; i++) {
    boxes[i].addEventListener("change", function (ev) {
      var r = ev.target.getAttribute("data-r"), on = ev.target.checked;
      hidden[r] = !on;
      var drawn = document.querySelectorAll('.route[data-r="' + r + '"], .marker[data-r="' + r + '"]');
      for (var j = 0; j < drawn.length; j++) drawn[j].classList.toggle("hidden", !on);
      if (pinned && String(pinned.r) === r) pinned = null;
      show(null);
    });
  }

  window.addEventListener("resize", sizeMarkers);
  window.flypathView = {data: data, setView: setView, view: function () { return view.slice(); },
                        nearest: nearest};
  setView(view);
  showPointer(null);
})();
