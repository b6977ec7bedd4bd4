/**
 * @file messages.h
 * @brief The package's generated messages and services, included in one place.
 *
 * The generated C++ types live in namespace `omni_topo_slam` (the package name), which is also
 * the core's namespace; the core's own types have other names (PlaceGraph, PlaceNode,
 * PlaceScore), so `omni_topo_slam::TopologicalMap`, `::Place` and `::RankedPlace` are the
 * messages. The core <-> message conversions are in src/ros/conversions.cpp.
 */
#pragma once

#include <omni_topo_slam/GetCurrentPlace.h>
#include <omni_topo_slam/GetMap.h>
#include <omni_topo_slam/GetPlaceImage.h>
#include <omni_topo_slam/GetRoute.h>
#include <omni_topo_slam/LoadMap.h>
#include <omni_topo_slam/MergeMap.h>
#include <omni_topo_slam/Place.h>
#include <omni_topo_slam/PlaceEdge.h>
#include <omni_topo_slam/PlaceEvent.h>
#include <omni_topo_slam/QueryPlace.h>
#include <omni_topo_slam/RankedPlace.h>
#include <omni_topo_slam/RouteStep.h>
#include <omni_topo_slam/SaveMap.h>
#include <omni_topo_slam/SetLabel.h>
#include <omni_topo_slam/SetMode.h>
#include <omni_topo_slam/TopologicalMap.h>
